#pragma once

#include <cstddef>
#include <cstdint>

namespace devices {

/// How a CAN bus carries the IMU (bench config `imu.can`, docs/can-protocol.md): plain numbers,
/// so that procedures and reports can hold a framing without the kernel's CAN headers. The CAN
/// layer uses this very type (devices::can::ImuFraming).
struct ImuFraming {
  /// Ids base..base+4 belong to the IMU (11-bit unless extended); a canid_t value.
  std::uint32_t base_id = 0x100;
  bool extended = false;  ///< 29-bit identifiers
  bool fd = false;        ///< one CAN FD frame per sample instead of four classic frames
};

/// Bytes of one IMU sample on the bus: four classic 8-byte frames or one 32-byte FD frame.
inline constexpr std::size_t imu_sample_bytes = 32;

}  // namespace devices
