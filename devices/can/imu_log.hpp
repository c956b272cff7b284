#pragma once

#include <filesystem>
#include <functional>
#include <span>
#include <vector>

#include "alignment/imu_sample.hpp"
#include "devices/decode_counts.hpp"
#include "devices/imu_framing.hpp"

namespace devices::can {

/// The IMU samples of a candump log, decoded by the same decoder as live data, with its counts.
struct ImuLog {
  std::vector<alignment::ImuSample> samples;
  DecodeCounts counts;
};

/// Reads and decodes the IMU's frames of a candump log; other nodes' frames are counted and
/// left out. \throws InputError for a line that is not a frame.
ImuLog read_imu_log(const std::filesystem::path& file, const ImuFraming& framing, double rate_hz);

/// As above, in the memory of one line whatever the log's length (read_candump's streaming
/// form): each decoded sample goes to `on_sample` in order, and the decoder's counts are
/// returned. Hours of records are read this way (reports/characterisation.hpp, `bench allan`).
DecodeCounts read_imu_log(const std::filesystem::path& file, const ImuFraming& framing,
                          double rate_hz,
                          const std::function<void(const alignment::ImuSample&)>& on_sample);

/// Writes samples as the IMU sends them: quantized with its rounding carried, the counter
/// taken from t_s x rate, each frame stamped with its sample's t_s. Flushed and fsync'd.
/// \throws std::system_error on an I/O error.
void write_imu_log(const std::filesystem::path& file, std::span<const alignment::ImuSample> samples,
                   const ImuFraming& framing, double rate_hz);

}  // namespace devices::can
