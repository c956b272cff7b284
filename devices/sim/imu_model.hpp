#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "alignment/earth.hpp"
#include "alignment/imu_sample.hpp"
#include "devices/sim/normal_stream.hpp"

namespace devices::sim {

/// Error model and thermal behaviour of the simulated IMU, SI units. The defaults are the
/// paper's IMU (fibre-optic gyros, quartz flexure accelerometers); docs/imu-model.md says where
/// each comes from.
struct ImuErrorModel {
  /// Gyro drift, constant per turn-on: mean + sigma * N(0, 1) per axis, body frame [rad/s].
  Eigen::Vector3d gyro_drift_mean = Eigen::Vector3d::Zero();
  double gyro_drift_sigma = 0.0045 * alignment::deg / alignment::hour;
  /// Gyro bias instability: a first-order Gauss-Markov drift of this 1-sigma [rad/s] and
  /// correlation time [s], drawn from its stationary spread at every turn-on.
  double gyro_instability_sigma = 0.0025 * alignment::deg / alignment::hour;
  double gyro_instability_tau_s = 600.0;
  /// Gyro rate random walk [rad/s/sqrt(s)]: 0.0005 deg/h/sqrt(h), from zero at every turn-on.
  double gyro_rate_random_walk = 0.0005 * alignment::deg / alignment::hour / 60.0;
  double angle_random_walk = 0.001 * alignment::deg / 60.0;  ///< 0.001 deg/sqrt(h) [rad/sqrt(s)]
  /// Accelerometer bias, constant per turn-on: mean + sigma * N(0, 1), body frame [m/s^2].
  Eigen::Vector3d accel_bias_mean = Eigen::Vector3d::Zero();
  double accel_bias_sigma = 20e-6 * alignment::g0;
  /// Accelerometer bias instability: Gauss-Markov, 1-sigma [m/s^2] and correlation time [s].
  double accel_instability_sigma = 2e-6 * alignment::g0;
  double accel_instability_tau_s = 900.0;
  double velocity_random_walk = 10e-6 * alignment::g0;  ///< 10 micro-g/sqrt(Hz) [m/s/sqrt(s)]
  /// Thermal bias: signed full-range change over -40..60 deg C per axis (3.7, 8.5, 6.5 mg).
  Eigen::Vector3d thermal_bias_range{3.7e-3 * alignment::g0, -8.5e-3 * alignment::g0,
                                     6.5e-3 * alignment::g0};
  /// Sensor temperature of the factory calibration (a warm IMU in a 20 deg C lab): no thermal
  /// bias there.
  double thermal_reference_c = 21.0;
  /// Warm-up transient of a fully cold IMU: change over the first 300 s after power-on per axis
  /// [m/s^2]. It is carried by the IMU's inner thermal state w (the electronics' heat reaching
  /// the proof mass), which settles while powered and relaxes back while unpowered, so a short
  /// restart of a warm IMU has almost none of it. The bias is -A g(1 - w) with
  /// g(u) = u (1 + warmup_curvature (u - 1)): not proportional to the inner deficit.
  Eigen::Vector3d warmup_change{1.3e-4 * alignment::g0, -1.0e-4 * alignment::g0,
                                2.0e-4 * alignment::g0};
  double warmup_tau_s = 500.0;       ///< time constant of the inner state while powered [s]
  double warmup_off_tau_s = 1000.0;  ///< its relaxation while unpowered [s]
  double warmup_curvature = 0.15;    ///< the shape g's curvature, |value| < 1 [1]
  /// Turn-on to turn-on spread (1-sigma, relative) of the transient's amplitude and of its time
  /// constant.
  double warmup_amplitude_spread = 0.04;
  double warmup_tau_spread = 0.03;
  /// Relative change of the amplitude per deg C of case temperature at power-on below
  /// warmup_reference_c (a colder IMU has more to warm up) [1/deg C], and its curvature
  /// [1/deg C^2].
  double warmup_ambient_coefficient = 0.003;
  double warmup_ambient_curvature = 1e-5;
  double warmup_reference_c = 20.0;
  double self_heating_c = 1.0;         ///< sensor rise above the case when powered [deg C]
  double self_heating_tau_s = 600.0;   ///< its time constant [s]
  double case_tau_s = 1800.0;          ///< time constant of the case following the air [s]
  double temperature_noise_c = 0.003;  ///< white noise of the temperature reading [deg C]
  /// Scale-factor errors and axis misalignments of each triad, fixed for the IMU (its serial
  /// number's): output = (I + k) truth + bias, k's diagonal the scale-factor errors, k(i, j) the
  /// sensitivity of axis i to the input along j (non-orthogonality and mounting) [1]. The
  /// defaults are a navigation-grade IMU's residuals after its factory calibration, 4 to 10
  /// arcsec and 5 to 60 ppm (docs/imu-model.md): what a bench calibration has to find.
  Eigen::Matrix3d accel_k = default_accel_k();
  Eigen::Matrix3d gyro_k = default_gyro_k();

  /// The defaults above.
  static Eigen::Matrix3d default_accel_k();
  static Eigen::Matrix3d default_gyro_k();

  /// An IMU without errors or noise (the thermal lags stay), for checks against theory.
  static ImuErrorModel ideal();
  /// This model with the thermal constants of one unit drawn within the ranges of
  /// docs/imu-model.md ("Units"): the same `unit_seed` gives the same unit.
  ImuErrorModel drawn_unit(std::uint64_t unit_seed) const;
};

/// The simulated IMU: true increments for an attitude history at a site, plus the error model.
///
/// Pure maths, no I/O and no clock: time advances only through sample() and advance(). The
/// sample counter restarts at every power-on and is the time base of each sample (t_s is the
/// time since power-on). Every turn-on draws a fresh gyro drift, accelerometer bias and warm-up
/// amplitude and time constant; the warm-up itself follows the inner thermal state, not the
/// time since power-on. Seeded and deterministic: the turn-on draws, the white noise and the
/// slow drifts come from three streams of the seed, so the n-th turn-on's errors are the same
/// whatever came before it.
class ImuModel {
 public:
  /// An unpowered IMU soaked at initial_temp_c, sampling at rate_hz when powered.
  ImuModel(const ImuErrorModel& model, const alignment::Site& site, double rate_hz,
           std::uint64_t seed, double initial_temp_c);

  /// Switches the power; switching on draws the turn-on errors and restarts the counter.
  void set_power(bool on);
  /// Whether the IMU is powered (it emits samples only then).
  bool powered() const { return powered_; }

  /// Advances the thermal state over dt seconds with the air at ambient_c, without emitting
  /// samples (soaks and preheats). While powered the counter moves on by round(dt * rate).
  void advance(double dt, double ambient_c);

  /// The next sample while the body turns from c_bn_begin to c_bn_end (C_b^n); the air is at
  /// ambient_c. \throws std::logic_error when unpowered.
  alignment::ImuSample sample(const Eigen::Matrix3d& c_bn_begin, const Eigen::Matrix3d& c_bn_end,
                              double ambient_c);

  /// The next sample of a body at rest at attitude c_bn.
  alignment::ImuSample sample(const Eigen::Matrix3d& c_bn, double ambient_c) {
    return sample(c_bn, c_bn, ambient_c);
  }

  /// Sample interval [s].
  double interval_s() const { return interval_; }
  /// Time since the last power-on, from the sample counter [s].
  double time_on_s() const { return static_cast<double>(counter_) * interval_; }
  /// True sensor and case temperatures [deg C].
  double sensor_temp_c() const { return case_c_ + heating_c_; }
  double case_temp_c() const { return case_c_; }

  /// Truth: this turn-on's gyro drift, body frame [rad/s].
  const Eigen::Vector3d& gyro_drift() const { return drift_; }
  /// Truth: this turn-on's constant accelerometer bias, body frame [m/s^2].
  const Eigen::Vector3d& turn_on_bias() const { return turn_on_bias_; }
  /// Truth: thermal bias at a sensor temperature [m/s^2].
  Eigen::Vector3d thermal_bias(double temp_c) const;
  /// Truth: the inner thermal state, 0 after a long unpowered soak, 1 when fully warm.
  double warmth() const { return warmth_; }
  /// Truth: the warm-up bias now, from the inner state and this turn-on's amplitude [m/s^2].
  Eigen::Vector3d warmup_bias() const;
  /// Truth: the warm-up bias of this turn-on after `time_on_s` more seconds powered [m/s^2].
  Eigen::Vector3d warmup_bias_after(double time_on_s) const;
  /// Truth: the slow drifts now (Gauss-Markov plus rate random walk of the gyros, Gauss-Markov
  /// of the accelerometers), body frame [rad/s] and [m/s^2].
  Eigen::Vector3d gyro_slow_drift() const { return gyro_gm_ + gyro_rrw_; }
  const Eigen::Vector3d& accel_slow_bias() const { return accel_gm_; }
  /// Truth: the whole accelerometer bias now [m/s^2].
  Eigen::Vector3d accel_bias() const;

 private:
  // The coefficients of the slow drifts' step over dt.
  struct DriftStep {
    double gyro_phi = 0.0;
    double accel_phi = 0.0;
    double gyro_q = 0.0;
    double accel_q = 0.0;
    double rrw_q = 0.0;
  };
  DriftStep drift_step(double dt) const;
  void step_thermal(double dt, double ambient_c);
  void step_drifts(double dt);

  ImuErrorModel model_;
  double interval_;
  double gravity_;
  Eigen::Vector3d omega_ie_n_;
  // The three streams of the seed, each keeping the second normal of its pairs.
  NormalStream turn_on_normal_;  // per turn-on draws
  NormalStream noise_normal_;    // per-sample white noise
  NormalStream drift_normal_;    // increments of the slow drifts
  bool powered_ = false;
  std::uint64_t counter_ = 0;
  double case_c_;
  double heating_c_ = 0.0;
  Eigen::Vector3d drift_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d turn_on_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_gm_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_rrw_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_gm_ = Eigen::Vector3d::Zero();
  double warmth_ = 0.0;
  Eigen::Vector3d warmup_amplitude_ = Eigen::Vector3d::Zero();  // of this turn-on, at warmth 0
  double warmup_tau_s_;                                         // of this turn-on
  // exp(-interval / tau) of the thermal lags, for the per-sample step.
  double case_decay_;
  double heating_decay_;
  double warmth_decay_;
  DriftStep sample_drift_step_;  // over one sample interval, for the per-sample step
  // Thermal bias = scale * (shape(T) - offset), per axis.
  Eigen::Vector3d thermal_scale_;
  Eigen::Vector3d thermal_offset_;
};

}  // namespace devices::sim
