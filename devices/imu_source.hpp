#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "alignment/imu_sample.hpp"
#include "devices/decode_counts.hpp"

namespace devices {

/// Data quality of an IMU stream: the decoder's counts plus what the reader itself saw.
struct ImuStreamStats {
  DecodeCounts decode;                 ///< per-frame outcomes (docs/can-protocol.md)
  std::uint64_t queue_overflows = 0;   ///< samples dropped because the consumer fell behind
  std::uint64_t transport_errors = 0;  ///< receive errors (truncated records, a lost link)
  std::uint64_t recorded_frames = 0;   ///< frames written to the current recording
};

/// A live source of IMU samples. The reader runs on its own and never waits for the consumer:
/// samples wait in a bounded queue, and what does not fit is counted, never hidden.
class ImuSource {
 public:
  virtual ~ImuSource() = default;

  /// Moves the samples that arrived since the last call into `out` (appended); never blocks.
  virtual std::size_t take(std::vector<alignment::ImuSample>& out) = 0;

  /// The stream's counts so far.
  virtual ImuStreamStats stats() const = 0;

  /// The IMU was switched on again: its counter restarts, queued samples are dropped.
  virtual void restart() = 0;

  /// Starts writing every received frame to a candump log (a trial's raw recording).
  virtual void start_recording(const std::filesystem::path& file) = 0;

  /// Stops the recording, flushed and fsync'd. \throws std::system_error on an I/O error.
  virtual void stop_recording() = 0;
};

}  // namespace devices
