#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "alignment/imu_sample.hpp"
#include "devices/can/imu_protocol.hpp"
#include "devices/can/transport.hpp"
#include "devices/decode_counts.hpp"

namespace devices::can {

/// The decoder's counts (a plain value type of the device interfaces).
using DecodeCounts = devices::DecodeCounts;

/// A decoded sample with its counter (unwrapped, since the decoder's start) and status bits.
struct DecodedSample {
  alignment::ImuSample sample;
  std::uint64_t counter = 0;
  std::uint8_t status = 0;
};

/// Sans-I/O decoder of the IMU protocol: frames in, samples out, in counter order.
///
/// Classic frames are assembled by the counter's low byte that every frame carries, so frames
/// may interleave across up to four samples; FD frames are whole samples. Samples are delivered
/// strictly in counter order: a sample older than the last delivered is counted out_of_order and
/// dropped. The sample time is counter x interval (the IMU's counter is the time base).
class ImuDecoder {
 public:
  /// Decodes the IMU at `framing.base_id` sampling at rate_hz; both framings are accepted.
  ImuDecoder(const ImuFraming& framing, double rate_hz);

  /// Feeds one frame; returns the sample it completes, if any.
  std::optional<DecodedSample> feed(const Frame& frame);

  /// The counts so far.
  const DecodeCounts& counts() const { return counts_; }

  /// Starts over for a new power-on (the IMU's counter restarts); counts are kept.
  void restart();

 private:
  struct Pending {
    bool used = false;
    std::uint8_t seq = 0;
    std::uint8_t present = 0;  // bit i: block i arrived
    int highest = -1;          // highest block index arrived
    std::uint64_t order = 0;   // creation order, to find the oldest
    std::array<std::uint8_t, sample_bytes> block{};
  };

  std::optional<DecodedSample> feed_classic(const Frame& frame, int index);
  std::optional<DecodedSample> complete(const std::uint8_t* block);
  void evict_older_than(std::uint64_t order);

  ImuFraming framing_;
  double interval_s_;
  DecodeCounts counts_;
  std::array<Pending, 4> pending_{};
  std::uint64_t next_order_ = 0;
  // The classic sample completed last, to recognise a repeat of one of its frames.
  bool have_completed_ = false;
  std::uint8_t completed_seq_ = 0;
  std::array<std::uint8_t, sample_bytes> completed_block_{};
  bool have_last_ = false;
  std::uint32_t last_counter_ = 0;  // 24-bit counter of the last delivered sample
  std::uint64_t counter_unwrapped_ = 0;
};

}  // namespace devices::can
