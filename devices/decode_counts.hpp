#pragma once

#include <cstdint>

namespace devices {

/// Samples lost as a fraction of those sent (`delivered + lost`, what the counter says); 0 when
/// none were sent. What decides whether a trial's window is repeated (bench config
/// `imu.max_loss_fraction`).
constexpr double loss_fraction(std::uint64_t delivered, std::uint64_t lost) {
  const std::uint64_t sent = delivered + lost;
  return sent == 0 ? 0.0 : static_cast<double>(lost) / static_cast<double>(sent);
}

/// Data-quality counts of a decoded IMU stream: what a trial reports, and what decides whether
/// it is repeated. Every frame with one of the IMU's ids lands in exactly one outcome. Plain
/// numbers, filled by the CAN decoder (devices/can/imu_decoder.hpp).
struct DecodeCounts {
  std::uint64_t frames = 0;              ///< frames with the IMU's ids
  std::uint64_t samples = 0;             ///< samples delivered
  std::uint64_t lost_samples = 0;        ///< missing from the counter sequence, for any reason
  std::uint64_t crc_errors = 0;          ///< complete samples whose CRC did not match
  std::uint64_t incomplete_samples = 0;  ///< classic: samples whose four frames never all came
  std::uint64_t duplicates = 0;          ///< repeated frames (classic) or samples (FD)
  std::uint64_t out_of_order = 0;        ///< frames or samples that came after a later one
  std::uint64_t malformed_frames = 0;    ///< wrong length or CAN FD flag for their id
  std::uint64_t unknown_ids = 0;         ///< frames of other nodes (not the IMU's)

  /// Samples lost or refused, as a fraction of the samples the counter says were sent.
  double loss_fraction() const { return devices::loss_fraction(samples, lost_samples); }
};

}  // namespace devices
