#include "devices/sim/imu_model.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "alignment/attitude.hpp"

namespace devices::sim {
namespace {

/// Shape of the thermal bias per axis: a sinh about a centre, flat near room temperature and
/// steep at the extremes like a quartz flexure accelerometer's. Deliberately not a polynomial,
/// so that the eq. 15 cubic has to approximate it.
constexpr double thermal_centre_c[3] = {15.0, 20.0, 25.0};
constexpr double thermal_width_c[3] = {25.0, 22.0, 28.0};
constexpr double range_low_c = -40.0;
constexpr double range_high_c = 60.0;

double thermal_shape(int axis, double temp_c) {
  return std::sinh((temp_c - thermal_centre_c[axis]) / thermal_width_c[axis]);
}

// The warm-up's shape against the inner deficit u = 1 - warmth: g(0) = 0, g(1) = 1.
double warmup_shape(double u, double curvature) {
  return u * (1.0 + curvature * (u - 1.0));
}

// Nominal amplitude of the warm-up from warmth 0: the bias is -A g(1 - warmth), and a fully cold
// start's deficit exp(-t / tau) makes A (1 - g(exp(-300 / tau))) the 5-minute change.
Eigen::Vector3d nominal_warmup_amplitude(const ImuErrorModel& m) {
  return m.warmup_change /
         (1.0 - warmup_shape(std::exp(-300.0 / m.warmup_tau_s), m.warmup_curvature));
}

}  // namespace

Eigen::Matrix3d ImuErrorModel::default_accel_k() {
  // Scale factors +40, -25, +60 ppm; misalignments 2e-5 to 5e-5 rad (4 to 10 arcsec).
  Eigen::Matrix3d k;
  k << 40e-6, 2.0e-5, -1.5e-5,  //
      3.0e-5, -25e-6, 2.5e-5,   //
      -1.0e-5, 4.0e-5, 60e-6;
  return k;
}

Eigen::Matrix3d ImuErrorModel::default_gyro_k() {
  // Scale factors +8, -5, +12 ppm; misalignments 1e-5 to 3e-5 rad (2 to 6 arcsec).
  Eigen::Matrix3d k;
  k << 8e-6, 1.5e-5, -2.0e-5,  //
      -1.0e-5, -5e-6, 3.0e-5,  //
      2.5e-5, -1.2e-5, 12e-6;
  return k;
}

ImuErrorModel ImuErrorModel::ideal() {
  ImuErrorModel m;
  m.gyro_drift_sigma = 0.0;
  m.gyro_instability_sigma = 0.0;
  m.gyro_rate_random_walk = 0.0;
  m.angle_random_walk = 0.0;
  m.accel_bias_sigma = 0.0;
  m.accel_instability_sigma = 0.0;
  m.velocity_random_walk = 0.0;
  m.thermal_bias_range.setZero();
  m.warmup_change.setZero();
  m.warmup_amplitude_spread = 0.0;
  m.warmup_tau_spread = 0.0;
  m.warmup_ambient_coefficient = 0.0;
  m.warmup_ambient_curvature = 0.0;
  m.temperature_noise_c = 0.0;
  m.accel_k.setZero();
  m.gyro_k.setZero();
  return m;
}

ImuErrorModel ImuErrorModel::drawn_unit(std::uint64_t unit_seed) const {
  std::mt19937_64 rng(unit_seed);
  const auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  // Log-uniform: a ratio as likely halved as doubled.
  const auto ratio = [&uniform](double lo, double hi) {
    return std::exp(uniform(std::log(lo), std::log(hi)));
  };
  ImuErrorModel m = *this;
  m.self_heating_tau_s = uniform(400.0, 700.0);
  m.self_heating_c = uniform(0.7, 2.0);
  m.warmup_tau_s = m.self_heating_tau_s * ratio(0.5, 4.0);
  m.warmup_off_tau_s = m.self_heating_tau_s * ratio(0.5, 4.0);
  m.case_tau_s = uniform(1200.0, 2400.0);
  for (int k = 0; k < 3; ++k)
    m.warmup_change(k) *= uniform(0.7, 1.3);
  m.warmup_curvature = uniform(-0.3, 0.3);
  m.warmup_ambient_coefficient = uniform(0.0, 0.006);
  m.warmup_ambient_curvature = uniform(-3e-5, 3e-5);
  return m;
}

ImuModel::ImuModel(const ImuErrorModel& model, const alignment::Site& site, double rate_hz,
                   std::uint64_t seed, double initial_temp_c)
    : model_(model),
      interval_(1.0 / rate_hz),
      gravity_(alignment::normal_gravity(site)),
      omega_ie_n_(alignment::earth_rate_n(site)),
      turn_on_normal_(seed),
      noise_normal_(seed ^ 0x6e6f697365ULL),
      drift_normal_(seed ^ 0x6472696674ULL),
      case_c_(initial_temp_c),
      warmup_tau_s_(model.warmup_tau_s),
      case_decay_(std::exp(-interval_ / model.case_tau_s)),
      heating_decay_(std::exp(-interval_ / model.self_heating_tau_s)),
      warmth_decay_(std::exp(-interval_ / model.warmup_tau_s)),
      sample_drift_step_(drift_step(interval_)) {
  for (int k = 0; k < 3; ++k) {
    const double full = thermal_shape(k, range_high_c) - thermal_shape(k, range_low_c);
    thermal_scale_(k) = model.thermal_bias_range(k) / full;
    thermal_offset_(k) = thermal_shape(k, model.thermal_reference_c);
  }
}

void ImuModel::set_power(bool on) {
  if (on && !powered_) {
    counter_ = 0;
    for (int k = 0; k < 3; ++k) {
      drift_(k) = model_.gyro_drift_mean(k) + model_.gyro_drift_sigma * turn_on_normal_();
      turn_on_bias_(k) = model_.accel_bias_mean(k) + model_.accel_bias_sigma * turn_on_normal_();
      gyro_gm_(k) = model_.gyro_instability_sigma * turn_on_normal_();
      accel_gm_(k) = model_.accel_instability_sigma * turn_on_normal_();
    }
    gyro_rrw_.setZero();
    // This turn-on's warm-up: its amplitude (spread, and larger for a colder IMU) and its time
    // constant; a negative draw beyond -1 sigma / spread is clipped to keep both positive.
    const double below = model_.warmup_reference_c - case_c_;
    const double amplitude =
        std::max(0.0, 1.0 + model_.warmup_amplitude_spread * turn_on_normal_()) *
        (1.0 + model_.warmup_ambient_coefficient * below +
         model_.warmup_ambient_curvature * below * below);
    warmup_amplitude_ = nominal_warmup_amplitude(model_) * std::max(0.0, amplitude);
    warmup_tau_s_ =
        model_.warmup_tau_s * std::max(0.1, 1.0 + model_.warmup_tau_spread * turn_on_normal_());
    warmth_decay_ = std::exp(-interval_ / warmup_tau_s_);
  }
  powered_ = on;
}

void ImuModel::step_thermal(double dt, double ambient_c) {
  const bool per_sample = dt == interval_;
  const double case_decay = per_sample ? case_decay_ : std::exp(-dt / model_.case_tau_s);
  const double heating_decay =
      per_sample ? heating_decay_ : std::exp(-dt / model_.self_heating_tau_s);
  // Exact solutions of the first-order lags for an air temperature constant over dt.
  case_c_ = ambient_c + (case_c_ - ambient_c) * case_decay;
  const double heating_target = powered_ ? model_.self_heating_c : 0.0;
  heating_c_ = heating_target + (heating_c_ - heating_target) * heating_decay;
  // The inner state settles towards 1 while powered and relaxes towards 0 while unpowered.
  if (powered_) {
    const double decay = per_sample ? warmth_decay_ : std::exp(-dt / warmup_tau_s_);
    warmth_ = 1.0 - (1.0 - warmth_) * decay;
  } else {
    warmth_ *= std::exp(-dt / model_.warmup_off_tau_s);
  }
}

ImuModel::DriftStep ImuModel::drift_step(double dt) const {
  // Exact discrete Gauss-Markov steps and a Wiener step, whatever dt is.
  DriftStep c;
  c.gyro_phi = std::exp(-dt / model_.gyro_instability_tau_s);
  c.accel_phi = std::exp(-dt / model_.accel_instability_tau_s);
  c.gyro_q = model_.gyro_instability_sigma * std::sqrt(1.0 - c.gyro_phi * c.gyro_phi);
  c.accel_q = model_.accel_instability_sigma * std::sqrt(1.0 - c.accel_phi * c.accel_phi);
  c.rrw_q = model_.gyro_rate_random_walk * std::sqrt(dt);
  return c;
}

void ImuModel::step_drifts(double dt) {
  const DriftStep c = dt == interval_ ? sample_drift_step_ : drift_step(dt);
  for (int k = 0; k < 3; ++k) {
    gyro_gm_(k) = gyro_gm_(k) * c.gyro_phi + c.gyro_q * drift_normal_();
    accel_gm_(k) = accel_gm_(k) * c.accel_phi + c.accel_q * drift_normal_();
    gyro_rrw_(k) += c.rrw_q * drift_normal_();
  }
}

void ImuModel::advance(double dt, double ambient_c) {
  step_thermal(dt, ambient_c);
  if (powered_) {
    step_drifts(dt);
    counter_ += static_cast<std::uint64_t>(std::llround(dt / interval_));
  }
}

Eigen::Vector3d ImuModel::thermal_bias(double temp_c) const {
  Eigen::Vector3d b;
  for (int k = 0; k < 3; ++k)
    b(k) = thermal_scale_(k) * (thermal_shape(k, temp_c) - thermal_offset_(k));
  return b;
}

Eigen::Vector3d ImuModel::warmup_bias() const {
  return -warmup_amplitude_ * warmup_shape(1.0 - warmth_, model_.warmup_curvature);
}

Eigen::Vector3d ImuModel::warmup_bias_after(double time_on_s) const {
  const double deficit = (1.0 - warmth_) * std::exp(-time_on_s / warmup_tau_s_);
  return -warmup_amplitude_ * warmup_shape(deficit, model_.warmup_curvature);
}

Eigen::Vector3d ImuModel::accel_bias() const {
  return turn_on_bias_ + accel_gm_ + thermal_bias(sensor_temp_c()) + warmup_bias();
}

alignment::ImuSample ImuModel::sample(const Eigen::Matrix3d& c_bn_begin,
                                      const Eigen::Matrix3d& c_bn_end, double ambient_c) {
  if (!powered_) throw std::logic_error("ImuModel::sample: the IMU is not powered");
  const double dt = interval_;
  alignment::ImuSample s;
  // Body rotation over the interval against inertial space: C_b1^b0 = C_n^b0 exp([w_ie dt x])
  // C_b1^n.
  if (c_bn_begin == c_bn_end) {
    s.dtheta = c_bn_begin.transpose() * omega_ie_n_ * dt;
  } else {
    const Eigen::Matrix3d earth_turn =
        alignment::quaternion_from_rotation_vector(omega_ie_n_ * dt).toRotationMatrix();
    s.dtheta = alignment::rotation_vector_from_dcm(c_bn_begin.transpose() * earth_turn * c_bn_end);
  }
  // Specific force +g up, averaged over the interval (the table's centripetal terms are zero
  // for an IMU at the centre of rotation).
  const Eigen::Vector3d f_n(0.0, 0.0, gravity_);
  s.dv = 0.5 * (c_bn_begin.transpose() + c_bn_end.transpose()) * f_n * dt;
  // What the triads sense of it: their scale factors and misalignments.
  s.dtheta += model_.gyro_k * s.dtheta;
  s.dv += model_.accel_k * s.dv;

  ++counter_;
  step_thermal(dt, ambient_c);
  step_drifts(dt);
  s.t_s = time_on_s();
  const Eigen::Vector3d bias = accel_bias();
  const Eigen::Vector3d drift = drift_ + gyro_slow_drift();
  const double sqrt_dt = std::sqrt(dt);
  for (int k = 0; k < 3; ++k) {
    s.dtheta(k) += drift(k) * dt + model_.angle_random_walk * sqrt_dt * noise_normal_();
    s.dv(k) += bias(k) * dt + model_.velocity_random_walk * sqrt_dt * noise_normal_();
  }
  s.temp_c = sensor_temp_c() + model_.temperature_noise_c * noise_normal_();
  return s;
}

}  // namespace devices::sim
