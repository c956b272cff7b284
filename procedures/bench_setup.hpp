#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "devices/imu_framing.hpp"
#include "devices/limits.hpp"

namespace procedures {

/// What a campaign needs to know of the IMU under test (bench config `imu`), in plain numbers.
struct ImuSetup {
  std::string serial = "UNKNOWN";  ///< calibration coefficients are kept per serial number
  double rate_hz = 200.0;          ///< its sample rate
  devices::ImuFraming framing;     ///< ids and framing, for its recordings (docs/can-protocol.md)
  /// A trial whose window lost more than this fraction of its samples is repeated.
  double max_loss_fraction = 0.0;
  /// The IMU's specified heading alignment accuracy [deg]: reports judge each series' mean
  /// error and precision against it.
  double heading_accuracy_deg = 0.05;
};

/// What procedures/ and reports/ need of a bench config (docs/bench-config.md), as a plain value:
/// built by bench/ (bench/bench_setup.hpp) from devices::config::BenchConfig, so that nothing
/// here sees a driver's type (a register map, an endpoint, a CAN transport). SI units.
struct BenchSetup {
  std::string file;           ///< the bench config, as named
  double latitude_rad = 0.0;  ///< site latitude
  double height_m = 0.0;      ///< site height above the ellipsoid
  bool has_turntable = false;
  bool has_chamber = false;
  bool has_power = false;                     ///< an IMU power output
  devices::TurntableLimits turntable_limits;  ///< meaningful with a turntable
  devices::ChamberLimits chamber_limits;      ///< meaningful with a chamber
  ImuSetup imu;
  /// The texts the config was loaded from, by path as read: the config itself and every profile.
  /// A campaign stores them with its own files, so a resume on an edited bench is refused.
  std::map<std::string, std::string> sources;
};

}  // namespace procedures
