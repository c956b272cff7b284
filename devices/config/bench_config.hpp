#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "devices/imu_framing.hpp"
#include "devices/limits.hpp"
#include "devices/modbus/device_link.hpp"
#include "devices/modbus/endpoint.hpp"
#include "devices/modbus/modbus_power_switch.hpp"
#include "devices/modbus/register_map.hpp"

namespace devices::config {

/// One Modbus device of the bench (bench config `devices.NAME`), with its profile loaded.
struct DeviceConfig {
  std::string name;  ///< "turntable", "chamber" or "power"
  std::filesystem::path profile_file;
  modbus::RegisterMap profile;    ///< loaded and validated
  modbus::Endpoint endpoint;      ///< port 0: a simulator picks one
  modbus::DriverOptions options;  ///< timeouts, retries, poll interval
};

/// The bench's IMU power output (bench config `devices.power`).
struct PowerConfig {
  DeviceConfig device;
  std::string imu_output;    ///< the coil that powers the IMU
  std::string imu_feedback;  ///< the discrete input that reads it back, or empty
  modbus::SafeState safe_state = modbus::SafeState::keep;
};

/// The IMU under test on its CAN bus (bench config `imu`).
struct ImuConfig {
  std::string serial = "UNKNOWN";  ///< calibration coefficients are kept per serial number
  double rate_hz = 200.0;          ///< its sample rate
  ImuFraming framing;              ///< ids and framing (docs/can-protocol.md)
  /// The CAN link of a real bench: "socketcan:IFACE" or "socketcand:HOST:PORT:BUS"; empty on a
  /// simulated bench (the simulator's in-host socket pair).
  std::string link;
  /// A trial whose window lost more than this fraction of its samples is repeated.
  double max_loss_fraction = 0.0;
  /// The IMU's specified heading alignment accuracy [deg]: reports judge each series' mean
  /// error and precision against it.
  double heading_accuracy_deg = 0.05;
};

/// The in-process simulation (bench config `simulation`): when present, `bench run` starts the
/// simulated devices in its own process instead of talking to hardware.
struct SimulationConfig {
  std::uint64_t seed = 1;  ///< of the simulated IMU: the same seed gives the same data
  /// Draws the IMU's thermal constants as one unit of the ranges of docs/imu-model.md
  /// ("Units"); absent: the shipped unit's.
  std::optional<std::uint64_t> unit_seed;
  /// Thermal constants set outright (after a unit's draw), any absent keeps its value: the
  /// inner state's time constants powered and unpowered [s], the self-heating [deg C] and its
  /// time constant [s], the case's time constant [s].
  std::optional<double> inner_on_tau_s;
  std::optional<double> inner_off_tau_s;
  std::optional<double> self_heating_c;
  std::optional<double> self_heating_tau_s;
  std::optional<double> case_tau_s;
  /// What the chamber's air reading adds to the true air [deg C] (a controller's sensor
  /// offset).
  double air_reading_offset_c = 0.0;
};

/// A bench configuration (docs/bench-config.md), in SI units after loading.
struct BenchConfig {
  std::string file;
  double latitude_rad = 0.0;  ///< site latitude
  double height_m = 0.0;      ///< site height above the ellipsoid
  std::optional<DeviceConfig> turntable;
  std::optional<DeviceConfig> chamber;
  std::optional<PowerConfig> power;
  TurntableLimits turntable_limits;  ///< required with a turntable
  ChamberLimits chamber_limits;      ///< required with a chamber
  ImuConfig imu;
  std::optional<SimulationConfig> simulation;
  /// The texts it was loaded from, by path as read: the config itself and every profile. A
  /// campaign stores them with its own files, so a resume on an edited bench is refused.
  std::map<std::string, std::string> sources;
};

/// Loads and validates a bench config and every profile it names.
///
/// Profiles are found by name in `devices/` beside the config (configs/devices/NAME.yaml), or
/// by a path relative to the config. \throws InputError naming the file, line and key for any
/// fault: unknown or missing keys, a bad endpoint, out-of-range limits, a profile of the wrong
/// kind, and every profile fault (load_profile()).
BenchConfig load_bench_config(const std::filesystem::path& file);
/// The same from `text`, the content of `file` (which names it in errors and locates its
/// profiles, read from the disk). \throws as load_bench_config().
BenchConfig parse_bench_config(const std::filesystem::path& file, std::string text);
/// The bench config as a campaign stored it: `file`'s text and those of its profiles from
/// `texts` (by path as read, as BenchConfig::sources holds them), nothing read from the disk, so
/// that a stored campaign is read with the bench it ran on even after the files changed.
/// \throws InputError naming `file` when `texts` lack it, or naming a profile they lack; as
/// load_bench_config().
BenchConfig stored_bench_config(const std::filesystem::path& file,
                                const std::map<std::string, std::string>& texts);

}  // namespace devices::config
