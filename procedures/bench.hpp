#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "alignment/earth.hpp"
#include "alignment/imu_sample.hpp"
#include "alignment/warmup.hpp"
#include "devices/chamber.hpp"
#include "devices/clock.hpp"
#include "devices/imu_source.hpp"
#include "devices/power_switch.hpp"
#include "devices/turntable.hpp"
#include "procedures/bench_setup.hpp"
#include "procedures/campaign.hpp"
#include "procedures/records.hpp"

namespace procedures {

/// What the bench last read of its devices, without asking them again (a status display).
struct BenchReadings {
  std::optional<devices::TurntableState> turntable;
  std::optional<devices::ChamberState> chamber;
  std::optional<devices::Lifecycle> turntable_lifecycle;  ///< empty: no such device
  std::optional<devices::Lifecycle> chamber_lifecycle;
  std::optional<devices::Lifecycle> power_lifecycle;
  bool imu_powered = false;
  double imu_temp_c = std::numeric_limits<double>::quiet_NaN();  ///< of the last sample
  devices::ImuStreamStats imu;
  double bench_time_s = 0.0;
  /// Whether a window or record is being recorded (a sample sink is set).
  bool recording = false;
  /// While recording, the accelerometer error of the last drain's samples (half a second of
  /// bench time) in body axes [m/s^2]: their mean specific force less what the IMU senses at
  /// rest at the turntable's last read attitude, as the monitor log has it per minute; NaN when
  /// not recording, when that drain had no sample or there is no turntable reading.
  Eigen::Vector3d window_accel_error_mps2 =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// The devices a campaign runs on, and the operations its steps are made of.
///
/// Every wait keeps the bench alive: every 0.5 s of bench time it drains the IMU into the current
/// sample sink (so the source's queue never overflows and every sample of a window is seen) and
/// reads the turntable (whose driver writes the heartbeat the controller's watchdog needs); every
/// 10 s it reads the chamber. Device failures throw devices::DeviceError;
/// the IMU stream stopping throws ImuStreamError.
class Bench {
 public:
  /// Receives the IMU's samples while the bench waits.
  using SampleSink = std::function<void(std::span<const alignment::ImuSample>)>;

  /// The devices must outlive the Bench; any of the three Modbus devices may be absent.
  Bench(const BenchSetup& config, devices::Clock& clock, devices::Turntable* turntable,
        devices::Chamber* chamber, devices::PowerSwitch* power, devices::ImuSource& imu);

  const BenchSetup& config() const noexcept { return config_; }
  alignment::Site site() const noexcept { return {config_.latitude_rad, config_.height_m}; }
  devices::Clock& clock() noexcept { return clock_; }
  devices::ImuSource& imu() noexcept { return imu_; }
  /// Bench clock time [s].
  double now_s() const { return clock_.seconds(); }

  /// Connects and activates every device.
  void start();
  /// Makes every device safe and leaves it connected; never throws.
  void safe_stop() noexcept;
  /// Connects and reads every device now, and drains the IMU: how a suspended campaign sees
  /// whether its fault has cleared. Returns the IMU samples drained (dropped).
  /// \throws devices::DeviceError when a device does not answer or reports a fault.
  std::size_t probe();
  /// The last readings (no device is asked; call from the bench's thread).
  BenchReadings readings() const;

  /// Where the IMU's samples go from now on (empty: drained and dropped).
  void set_sink(SampleSink sink);
  /// Called at every monitor interval of every wait (progress displays, stop requests: what
  /// it throws ends the wait).
  void set_monitor(std::function<void()> monitor);
  /// Receives the monitor log: one record per bench minute of waiting (docs/store.md).
  void set_log(std::function<void(const MonitorRecord&)> log);

  /// Waits `seconds` of bench time, keeping the bench alive.
  void hold(double seconds);
  /// Sets the chamber; with `wait_stable`, waits until the air is stable in the bench's band
  /// for the bench's time. The wait's limit comes from the distance and the ramp limit.
  void set_chamber(double set_point_c, bool wait_stable);
  /// Moves the turntable to a position and waits until it has settled there (activating it
  /// first if needed).
  void move_to(const Position& position);
  /// Runs the outer (heading) axis at `rate` [rad/s] and waits until it is at that rate
  /// (activating the table first if needed).
  void run_outer_rate(double rate);
  /// Brings the outer axis to a controlled stop and waits until it is at rest.
  void stop_outer();
  /// Switches the turntable's servos off (long soaks: no motor heat, nothing to watch).
  void rest_turntable();
  /// Switches the IMU's power and waits for the feedback. Switching on restarts the stream
  /// (its counter starts again); the next sample is the first after power-on.
  void set_imu_power(bool on);
  /// Whether the IMU was last switched on.
  bool imu_powered() const noexcept { return imu_on_; }
  /// The sensor temperature of the first sample after the last power-on [deg C]; NaN before
  /// it came, or when the bench did not switch the IMU on itself.
  double power_on_temp_c() const noexcept { return power_on_temp_c_; }
  /// How the bench switched the IMU before its last power-on (eq. 16's argument), from the
  /// first state it saw; empty when it has not switched the IMU on itself.
  const alignment::PowerHistory& power_history() const noexcept { return power_on_history_; }
  /// Keeps the bench alive until `count` samples reached the sink since the call, or throws
  /// ImuStreamError when no sample came for `stall_s` of bench time.
  void collect(std::size_t count, double stall_s = 10.0);

  /// The last turntable reading (read now if there is none).
  devices::TurntableState turntable_state();
  /// What the IMU senses at rest at the turntable's attitude, C_n^b g^n [m/s^2, body axes].
  Eigen::Vector3d rest_specific_force_b();
  /// The chamber's air temperature now [deg C]; NaN on a bench without a chamber.
  double chamber_air_c();

 private:
  void pump();
  void connect_turntable();
  void start_chamber();
  void start_power();
  void log(std::span<const alignment::ImuSample> samples);
  void await(devices::Status status, double timeout_s, const std::string& what);

  BenchSetup config_;
  devices::Clock& clock_;
  devices::Turntable* turntable_;
  devices::Chamber* chamber_;
  devices::PowerSwitch* power_;
  devices::ImuSource& imu_;
  SampleSink sink_;
  std::function<void()> monitor_;
  std::function<void(const MonitorRecord&)> log_;
  // The monitor log's current minute: its start and the sums of its samples.
  double log_start_s_ = std::numeric_limits<double>::quiet_NaN();
  double log_temp_sum_ = 0.0;
  Eigen::Vector3d log_dv_sum_ = Eigen::Vector3d::Zero();
  std::uint64_t log_samples_ = 0;
  std::vector<alignment::ImuSample> buffer_;
  double last_temp_c_ = std::numeric_limits<double>::quiet_NaN();
  // The accelerometer error of the last drain's samples while a sink is set (readings()).
  Eigen::Vector3d window_accel_error_ =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::size_t delivered_ = 0;  // samples given to the sink since the last collect()
  bool imu_on_ = false;
  double power_on_temp_c_ = std::numeric_limits<double>::quiet_NaN();
  bool awaiting_first_sample_ = false;
  // The power's closed intervals (alignment::PowerHistory's signs) and when the open one began.
  alignment::PowerHistory intervals_;
  double power_since_s_ = std::numeric_limits<double>::quiet_NaN();
  alignment::PowerHistory power_on_history_;
  std::optional<devices::TurntableState> turntable_state_;
  std::optional<devices::ChamberState> chamber_state_;
  double chamber_read_s_ = 0.0;
};

/// A raw recording of the IMU with a sink for its samples, from construction to finish(): the
/// candump log of a trial's window or a calibration record. Destroyed unfinished (an error),
/// it still closes the log, fsync'd, so the interrupted record's data is kept.
class Recording {
 public:
  /// Starts recording to `file` and feeds the samples to `sink`.
  Recording(Bench& bench, const std::filesystem::path& file, Bench::SampleSink sink);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;
  /// Stops: the sink is removed and the log closed. \throws std::system_error on an I/O error.
  void finish();

 private:
  Bench& bench_;
  bool finished_ = false;
};

/// The IMU stream stopped: no sample for longer than a wait allows.
class ImuStreamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace procedures
