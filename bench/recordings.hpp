#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "alignment/imu_sample.hpp"
#include "devices/imu_framing.hpp"

namespace CLI {  // NOLINT(readability-identifier-naming): CLI11's own namespace
class App;
}

namespace bench {

/// How a recording's IMU data is framed when it is a CAN log (`.log`); CSV files need none.
struct CanLogOptions {
  std::string base_id = "0x100";  ///< the IMU's base CAN identifier (hex or decimal)
  bool extended = false;          ///< 29-bit identifiers
  bool fd = false;                ///< write CAN FD frames (reading accepts both framings)
};

/// Adds --can-id, --can-extended and (for writers) --fd to a command.
void add_can_log_options(CLI::App& cmd, CanLogOptions& options, bool writer);

/// Adds the site of a recording to a command: --latitude (required) and --height [deg, m].
void add_site_options(CLI::App& cmd, double& latitude_deg, double& height_m);

/// Reads a recording by its extension: `.csv` (docs/recording-format.md) or `.log` (a candump
/// log of the IMU's frames, docs/can-protocol.md, decoded at rate_hz). A log whose decoder
/// counted lost, corrupt or out-of-order samples is refused: an alignment over a gap would be
/// silently wrong. \throws devices::InputError naming the file and the reason.
std::vector<alignment::ImuSample> read_recording(const std::filesystem::path& file,
                                                 const CanLogOptions& can, double rate_hz);

/// As above, with the framing of a bench config's IMU (procedures::ImuSetup::framing).
std::vector<alignment::ImuSample> read_recording(const std::filesystem::path& file,
                                                 const devices::ImuFraming& framing,
                                                 double rate_hz);

/// Reads a recording as read_recording() does, in the memory of one line whatever its length:
/// each sample goes to `on_sample` in order, and the same faults throw, a log's gaps once it
/// has been read to its end (the samples given before are then to be discarded). Returns the
/// number of samples.
std::size_t read_recording(const std::filesystem::path& file, const devices::ImuFraming& framing,
                           double rate_hz,
                           const std::function<void(const alignment::ImuSample&)>& on_sample);

/// As above, with the framing of --can-id and --can-extended (parsed for a `.log` only).
std::size_t read_recording(const std::filesystem::path& file, const CanLogOptions& can,
                           double rate_hz,
                           const std::function<void(const alignment::ImuSample&)>& on_sample);

/// Writes a recording in the format its extension names (`.csv` or `.log`).
void write_recording(const std::filesystem::path& file,
                     std::span<const alignment::ImuSample> samples, const CanLogOptions& can,
                     double rate_hz);

}  // namespace bench
