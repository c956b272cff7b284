#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <vector>

#include <Eigen/Core>

#include "alignment/attitude.hpp"

/// The simulated world: the truth that every simulated device shows (turntable axes, chamber
/// air, relay coils). Simulators are real servers; this is what they serve.
namespace devices::sim {

/// The three turntable axes, outermost first (indices into the World's axis arrays).
inline constexpr std::size_t outer_axis = 0;   ///< azimuth: turns about the vertical
inline constexpr std::size_t middle_axis = 1;  ///< pitch: turns about the outer frame's x
inline constexpr std::size_t inner_axis = 2;   ///< roll: turns about the middle frame's y

/// Limits an axis controller enforces (its setup registers): SI units.
struct AxisSetup {
  bool continuous = false;  ///< slip rings: no angle limits, angles wrap into [0, 2 pi)
  double min_rad = -3.14;   ///< angle range when not continuous [rad]
  double max_rad = 3.14;
  double max_rate = 5.0;    ///< [rad/s]
  double max_accel = 10.0;  ///< [rad/s^2]
};

/// Physical constants of the simulated bench (docs/device-profiles.md "Simulators").
struct WorldConfig {
  /// Servo loop: actual angle follows the profile generator's reference as a second-order
  /// system, which gives the tracking lag and the settling after a move.
  double servo_frequency_hz = 5.0;
  double servo_damping = 0.7;
  /// Encoder resolution: 2^24 counts per turn (0.0000215 deg), a 24-bit absolute encoder.
  double encoder_resolution_rad = 6.283185307179586 / 16777216.0;
  /// Chamber: the air follows the controller's working set point as a second-order system
  /// (the control loop closed around the air's lag: time constant, damping -> a little
  /// overshoot), never faster than the heater/cooler can change it.
  double air_initial_c = 20.0;
  double air_time_constant_s = 105.0;
  double air_damping = 0.7;
  double air_max_rate_c_per_s = 5.0 / 60.0;
  /// What the controller's air reading adds to the true air [deg C]: its sensor's offset.
  double air_reading_offset_c = 0.0;
  /// Relay module: number of coils, and which one switches the IMU's power.
  std::size_t relay_outputs = 8;
  std::size_t imu_power_output = 0;
};

/// What one axis is doing, as its controller shows it (sampled under the World's lock).
struct AxisTruth {
  enum class Mode { off, position, rate, stopping };
  double angle_rad = 0.0;    ///< true angle (continuous axes wrapped into [0, 2 pi))
  double encoder_rad = 0.0;  ///< the angle as the encoder reports it (quantised)
  double rate = 0.0;         ///< true rate [rad/s]
  double target_rad = 0.0;   ///< position target (or hold point) [rad]
  Mode mode = Mode::off;
  bool enabled = false;  ///< servo on (operation enabled)
  bool moving = false;
  bool in_position = false;  ///< within the window for the window time (position mode)
  bool at_rate = false;      ///< rate mode: the commanded rate is reached
  bool fault = false;
  bool limit = false;            ///< a limit clamped a command or stopped a motion
  std::uint16_t error_code = 0;  ///< CiA 402 style error code, 0 when no fault
};

/// The simulated world shared by all simulated devices (and the simulated IMU).
///
/// Thread-safe: one mutex, so several simulator threads share one world. Time moves only
/// through advance() / advance_to(), in sub-steps of 1 ms (axes) and 0.5 s (air). It reads
/// no clock: the servers advance it to their Clock's time before each request.
///
/// Mounting convention (docs/device-profiles.md): the IMU's body frame equals the inner
/// gimbal's frame, and at all-zero angles body x points east, y north, z up. Then
/// C_b^n = alignment::dcm_from_euler({outer, middle, inner}): the outer angle is the heading
/// (clockwise seen from above), the middle angle the pitch (nose up), the inner angle the roll
/// (right side down).
///
/// The IMU's own case and sensor temperatures are not here: devices/sim/imu_model has that
/// thermal model; the simulated IMU reads table_angles(), air_temp_c() and imu_powered() each
/// step.
class World {
 public:
  explicit World(WorldConfig config = {});

  /// World time since construction [s].
  double time_s() const;
  /// Moves time forward by dt_s (nothing happens for dt_s <= 0).
  void advance(double dt_s);
  /// Moves time forward to t_s if it is ahead (idempotent: several servers may call it).
  void advance_to(double t_s);

  // --- turntable ---------------------------------------------------------------------------
  /// Sets the limits an axis controller enforces.
  void set_axis_limits(std::size_t axis, const AxisSetup& limits);
  /// Limits of an axis.
  AxisSetup axis_limits(std::size_t axis) const;
  /// Switches an axis' servo on or off (on is refused while faulted, interlocked or with the
  /// watchdog expired). Switching off while moving first stops the axis.
  void enable_axis(std::size_t axis, bool on);
  /// Starts a move to `target_rad` at up to `rate` and `accel` (clamped to the limits; a
  /// target outside the range is clamped and flags the limit). Continuous axes take the
  /// shorter way round.
  void command_position(std::size_t axis, double target_rad, double rate, double accel);
  /// Runs at `rate` (ramping at `accel`), clamped to the limits.
  void command_rate(std::size_t axis, double rate, double accel);
  /// Controlled stop at `accel` (0: the axis' max), then holds where it stopped.
  void command_stop(std::size_t axis, double accel);
  /// In-position window and the time the axis must stay in it [rad], [s].
  void set_position_window(std::size_t axis, double window_rad, double time_s);
  /// Clears a fault if its cause is gone (an injected fault must be cleared first), and an
  /// expired watchdog if the heartbeat is back.
  void reset_fault(std::size_t axis);
  /// Injects (or clears) an axis fault: the axis stops and reports a fault.
  void set_axis_fault(std::size_t axis, bool fault);
  /// Opens or closes the safety interlock (door, emergency stop chain). Open stops all axes.
  void set_interlock_open(bool open);
  /// Whether the interlock is closed (motion allowed).
  bool interlock_closed() const;
  /// A heartbeat write: a changed value restarts the watchdog.
  void heartbeat(std::uint16_t value);
  /// Watchdog timeout [s]; 0 switches the watchdog off. Clears an expiry.
  void set_watchdog_timeout(double timeout_s);
  /// Whether the watchdog expired (all axes were stopped). It stays expired until a fault
  /// reset once the heartbeat is back (or a new timeout is set), as a CiA 402 fault would.
  bool watchdog_expired() const;
  /// The state of one axis.
  AxisTruth axis(std::size_t axis) const;
  /// The true axis angles as the IMU's heading, pitch and roll (mounting convention above), a
  /// continuous axis unwrapped [rad].
  alignment::Euler table_angles() const;
  /// C_b^n of the IMU on the table, from the true axis angles.
  Eigen::Matrix3d c_bn() const;

  // --- chamber -----------------------------------------------------------------------------
  /// The controller's set point and its ramp-to-set-point rate (0: no ramp) [deg C], [C/s].
  void set_chamber_control(double set_point_c, double ramp_c_per_s);
  /// True air temperature in the chamber [deg C].
  double air_temp_c() const;
  /// The air as the controller reads it, and regulates it: the true air plus the reading's
  /// offset, so the true air settles the offset away from the set point [deg C].
  double air_reading_c() const;
  /// The controller's working (ramping) set point [deg C].
  double working_set_point_c() const;
  /// Set point given to set_chamber_control() [deg C].
  double chamber_set_point_c() const;

  // --- relay module ------------------------------------------------------------------------
  /// Number of relay outputs.
  std::size_t relay_outputs() const { return config_.relay_outputs; }
  /// Switches a relay coil. \throws std::out_of_range for a coil the module does not have.
  void set_coil(std::size_t output, bool on);
  /// State of a relay coil.
  bool coil(std::size_t output) const;
  /// Whether the coil named as the IMU's power output is on.
  bool imu_powered() const;

 private:
  struct Axis {
    AxisSetup limits;
    AxisTruth::Mode mode = AxisTruth::Mode::off;
    bool enabled = false;
    bool fault = false;
    bool injected_fault = false;
    bool limit = false;
    double x = 0.0;       // actual angle (unwrapped) [rad]
    double xd = 0.0;      // actual rate [rad/s]
    double r = 0.0;       // reference angle [rad]
    double rv = 0.0;      // reference rate [rad/s]
    double target = 0.0;  // position target, unwrapped [rad]
    double v_max = 0.0;   // profile rate of the current move [rad/s]
    double a_max = 0.0;   // profile acceleration of the current move [rad/s^2]
    double rate_cmd = 0.0;
    double window = 1e-5;
    double window_time = 0.1;
    double in_window_since = -1.0;  // world time the axis entered the window, <0: not in it
    bool disable_after_stop = false;
  };

  void step_axis(Axis& a, double dt);
  void settle_check(Axis& a);
  void stop_axis(Axis& a, double accel);
  AxisTruth truth(const Axis& a) const;
  void step_air(double dt);
  void advance_locked(double dt);

  WorldConfig config_;
  mutable std::mutex mutex_;
  double time_ = 0.0;
  double axis_time_debt_ = 0.0;
  double air_time_debt_ = 0.0;
  std::array<Axis, 3> axes_;
  bool interlock_open_ = false;
  std::uint16_t last_heartbeat_ = 0;
  double last_heartbeat_time_ = 0.0;
  double watchdog_timeout_ = 0.0;
  bool watchdog_expired_ = false;
  double set_point_c_;
  double ramp_c_per_s_ = 0.0;
  double working_sp_c_;
  double air_c_;
  double air_rate_ = 0.0;
  std::vector<bool> coils_;
};

}  // namespace devices::sim
