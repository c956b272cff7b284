#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "alignment/imu_sample.hpp"
#include "devices/can/transport.hpp"
#include "devices/imu_framing.hpp"

/// The IMU frame protocol (docs/can-protocol.md, configs/can/imu.dbc): one IMU sample is 32
/// bytes, carried either by four classic CAN frames (ids base+0..base+3) or by one CAN FD
/// frame (id base+4) holding the same four 8-byte blocks back to back.
namespace devices::can {

/// Resolutions and ranges of the sample fields (docs/can-protocol.md says why they suffice).
namespace imu_lsb {
inline constexpr double dtheta_rad = 2e-10;  ///< angle increment: 28-bit signed, +-0.0268 rad
inline constexpr double dv_mps = 4e-9;       ///< velocity increment: 28-bit signed, +-0.537 m/s
inline constexpr double temp_c = 0.005;      ///< sensor temperature: 16-bit signed, +-163.8 C
}  // namespace imu_lsb

/// Status bits of a sample.
namespace imu_status {
inline constexpr std::uint8_t powered_up = 0x01;  ///< start-up finished, data valid
inline constexpr std::uint8_t bit_passed = 0x02;  ///< built-in test passed
}  // namespace imu_status

inline constexpr int frames_per_sample = 4;  ///< classic framing
inline constexpr int fd_frame_offset = 4;    ///< the FD frame's id is base + 4
inline constexpr std::size_t sample_bytes = imu_sample_bytes;
inline constexpr std::uint32_t counter_modulus = 1u << 24;  ///< the counter is 24 bits

/// How a bus carries the IMU: framing and base identifier (a plain value type of the device
/// interfaces; its base_id is a canid_t).
using ImuFraming = devices::ImuFraming;
static_assert(sizeof(canid_t) == sizeof(ImuFraming::base_id) && canid_t(-1) > 0,
              "an ImuFraming base_id holds any canid_t unchanged");

/// One sample in the protocol's integer units.
struct RawImuSample {
  std::uint32_t counter = 0;             ///< 24-bit sample counter, since power-on
  std::array<std::int32_t, 3> dtheta{};  ///< in imu_lsb::dtheta_rad
  std::array<std::int32_t, 3> dv{};      ///< in imu_lsb::dv_mps
  std::int16_t temp = 0;                 ///< in imu_lsb::temp_c
  std::uint8_t status = 0;
};

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over the first 30 bytes of a sample block.
std::uint16_t sample_crc(const std::uint8_t* block);

/// Packs a sample into its 32-byte block, CRC included.
std::array<std::uint8_t, sample_bytes> pack(const RawImuSample& s);

/// Unpacks a 32-byte block; nullopt when the CRC does not match.
std::optional<RawImuSample> unpack(const std::uint8_t* block);

/// The frames of one sample on the bus: four classic frames, or one FD frame (the rest empty).
struct SampleFrames {
  std::array<Frame, frames_per_sample> frames{};
  int count = 0;
};

/// Encodes a sample for a framing.
SampleFrames encode(const RawImuSample& s, const ImuFraming& framing);

/// Physical values to protocol units the way the IMU's firmware does it: each increment is
/// rounded to its LSB and the rounding error is carried into the next sample, so that the sum of
/// the transmitted increments never drifts from the true sum by more than one LSB. Values out of
/// range saturate (a flat line, never a wrapped one).
class IncrementQuantizer {
 public:
  /// The next sample in protocol units.
  RawImuSample next(const alignment::ImuSample& s, std::uint32_t counter, std::uint8_t status);

  /// Forgets the carried residuals (at power-on).
  void reset() { residual_.fill(0.0); }

 private:
  std::array<double, 6> residual_{};  // dtheta x y z, dv x y z, in LSBs
};

/// Protocol units to physical values; t_s = counter x interval (the counter unwrapped by the
/// caller into `counter_unwrapped`).
alignment::ImuSample to_physical(const RawImuSample& s, std::uint64_t counter_unwrapped,
                                 double interval_s);

}  // namespace devices::can
