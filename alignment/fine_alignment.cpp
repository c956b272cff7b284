#include "alignment/fine_alignment.hpp"

#include <algorithm>
#include <cmath>

#include "alignment/coarse_alignment.hpp"
#include "alignment/strapdown.hpp"

namespace alignment {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr int phi = index(State::phi);
constexpr int dv = index(State::dv);
constexpr int eps = index(State::eps);
constexpr int nabla = index(State::nabla);
/// The states that move (attitude, velocity) and the sensor errors (drift, bias), in that order.
constexpr int moving = eps;
constexpr int sensor = state_count - moving;

/// Checks the samples and returns the constant interval, or a status.
Status check_samples(std::span<const ImuSample> samples, double& interval) {
  if (samples.empty()) return Status::empty_input;
  if (samples.size() < 2) return Status::too_short;
  const double first = samples[1].t_s - samples[0].t_s;
  if (!(first > 0.0)) return Status::irregular_interval;
  // Time stamps come from a sample counter; a tenth of a percent of jitter is rounding, more is
  // a lost or repeated sample.
  const double tolerance = 1e-3 * first;
  // The mean over the whole span: a single difference of two large time stamps (an hour after
  // power-on) carries their rounding, 1e-13 s, into every use of the interval.
  interval = (samples.back().t_s - samples.front().t_s) / static_cast<double>(samples.size() - 1);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const ImuSample& s = samples[k];
    if (!std::isfinite(s.t_s) || !s.dtheta.allFinite() || !s.dv.allFinite()) {
      return Status::non_finite;
    }
    if (k > 0 && std::abs(s.t_s - samples[k - 1].t_s - first) > tolerance) {
      return Status::irregular_interval;
    }
  }
  return Status::ok;
}

/// The error-state filter: covariance, the estimated sensor errors fed back, the model.
class ZeroVelocityFilter {
 public:
  ZeroVelocityFilter(const FineAlignmentConfig& c, const Site& site) : config_(c) {
    StateVector s0;
    s0 << c.initial_tilt_sigma, c.initial_tilt_sigma, c.initial_heading_sigma,
        Vector3d::Constant(c.initial_velocity_sigma), Vector3d::Constant(c.gyro_drift_sigma),
        Vector3d::Constant(c.accel_bias_sigma);
    p_ = s0.array().square().matrix().asDiagonal();
    const Vector3d w = earth_rate_n(site);
    attitude_dynamics_ = -skew(w);
    velocity_dynamics_ = -2.0 * skew(w);
  }

  /// Propagates the covariance over t seconds with the mean attitude and specific force.
  ///
  /// The transition is I + F t + (F t)^2 / 2. The sensor errors are constants of the model, so
  /// F's rows for them are zero and the transition's are the identity: only its top six rows
  /// (attitude and velocity), Phi_t, are formed, and P' = Phi P Phi^T is assembled by blocks,
  /// a third of the work of the full 12x12 products:
  ///   P'_aa = Phi_t P Phi_t^T,  P'_as = (Phi_t P)_s,  P'_ss = P_ss  (a: phi, dv; s: eps, nabla).
  void predict(const Matrix3d& c_bn, const Vector3d& f_n, double t) {
    Eigen::Matrix<double, moving, state_count> ft =
        Eigen::Matrix<double, moving, state_count>::Zero();
    ft.block<3, 3>(phi, phi) = attitude_dynamics_ * t;
    ft.block<3, 3>(phi, eps) = -c_bn * t;
    ft.block<3, 3>(dv, phi) = skew(f_n) * t;
    ft.block<3, 3>(dv, dv) = velocity_dynamics_ * t;
    ft.block<3, 3>(dv, nabla) = c_bn * t;
    // (F t)^2's top rows: F t's zero bottom rows leave only its left columns in the product.
    Eigen::Matrix<double, moving, state_count> transition =
        ft + 0.5 * ft.leftCols<moving>().lazyProduct(ft);
    transition.leftCols<moving>().diagonal().array() += 1.0;
    const Eigen::Matrix<double, moving, state_count> tp = transition.lazyProduct(p_);
    p_.topLeftCorner<moving, moving>() = tp.lazyProduct(transition.transpose());
    p_.topRightCorner<moving, sensor>() = tp.rightCols<sensor>();
    p_.bottomLeftCorner<sensor, moving>() = tp.rightCols<sensor>().transpose();
    // White gyro and accelerometer noise, isotropic, so C Q C^T = Q.
    const double q_phi = config_.angle_random_walk * config_.angle_random_walk * t;
    const double q_dv = config_.velocity_random_walk * config_.velocity_random_walk * t;
    for (int k = 0; k < 3; ++k) {
      p_(phi + k, phi + k) += q_phi;
      p_(dv + k, dv + k) += q_dv;
    }
  }

  /// Zero-velocity update: the computed velocity is the velocity error. Returns the estimate.
  StateVector update(const Vector3d& v_n) {
    Matrix3d s = p_.block<3, 3>(dv, dv);
    s.diagonal().array() += config_.zero_velocity_sigma * config_.zero_velocity_sigma;
    const Eigen::Matrix<double, state_count, 3> k = p_.middleCols<3>(dv).lazyProduct(s.inverse());
    StateVector x = k * v_n;
    // lazyProduct reads p_ as it goes: the product is stored before p_ changes.
    const StateMatrix kp = k.lazyProduct(p_.middleRows<3>(dv));
    p_ -= kp;
    p_ = 0.5 * (p_ + p_.transpose()).eval();
    return x;
  }

  const StateMatrix& covariance() const { return p_; }

 private:
  const FineAlignmentConfig& config_;
  StateMatrix p_;
  Matrix3d attitude_dynamics_;  // -[omega_ie x]
  Matrix3d velocity_dynamics_;  // -[2 omega_ie x]
};

}  // namespace

double slope_indicator_sigma(const FineAlignmentConfig& config, double duration_s,
                             const Site& site) {
  const double t = duration_s;
  const double g = normal_gravity(site);
  const double arw = config.angle_random_walk;
  const double vrw = config.velocity_random_walk;
  const double rate_var = arw * arw / (5.0 * t) + 12.0 * vrw * vrw / (g * g * t * t * t);
  return std::sqrt(rate_var) / (wgs84::omega_ie * std::cos(site.latitude_rad));
}

AlignmentResult align(std::span<const ImuSample> all, const Site& site,
                      const FineAlignmentConfig& config) {
  AlignmentResult r;
  if (!(config.window_s > 0.0) || !(config.coarse_s > 0.0) || config.coarse_s > config.window_s ||
      !(config.update_period_s > 0.0)) {
    r.status = Status::invalid_config;
    return r;
  }
  if (all.size() < 2) {
    r.status = all.empty() ? Status::empty_input : Status::too_short;
    return r;
  }
  const double first_interval = all[1].t_s - all[0].t_s;
  if (!(first_interval > 0.0)) {
    r.status = Status::irregular_interval;
    return r;
  }
  const auto needed = static_cast<std::size_t>(std::llround(config.window_s / first_interval));
  if (all.size() < needed) {
    r.status = Status::too_short;
    return r;
  }
  const std::span<const ImuSample> samples = all.first(needed);
  double dt = 0.0;
  r.status = check_samples(samples, dt);
  if (r.status != Status::ok) return r;
  r.samples = samples.size();
  r.sample_interval_s = dt;
  r.duration_s = dt * static_cast<double>(samples.size());

  const auto coarse_count = static_cast<std::size_t>(std::llround(config.coarse_s / dt));
  const CoarseResult coarse =
      coarse_align(samples.first(std::max<std::size_t>(coarse_count, 2)), site);
  const CoarseResult analytic = coarse_align(samples, site);
  if (coarse.status != Status::ok || analytic.status != Status::ok) {
    r.status = coarse.status != Status::ok ? coarse.status : analytic.status;
    return r;
  }
  r.coarse = coarse.attitude;
  r.analytic_heading = analytic.attitude.heading;

  Strapdown nav(site, Eigen::Quaterniond(coarse.c_bn));
  ZeroVelocityFilter filter(config, site);
  Vector3d drift = Vector3d::Zero();  // fed-back estimates, body frame
  Vector3d bias = Vector3d::Zero();
  const auto steps_per_update =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(config.update_period_s / dt)));
  if (config.keep_history) r.history.reserve(samples.size() / steps_per_update + 1);

  Vector3d sum_dv_n = Vector3d::Zero();
  std::size_t steps = 0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const Vector3d dtheta = samples[k].dtheta - drift * dt;
    const Vector3d dv_b = samples[k].dv - bias * dt;
    nav.update(dtheta, dv_b, dt);
    sum_dv_n += nav.q_bn() * dv_b;
    ++steps;
    if (steps < steps_per_update && k + 1 < samples.size()) continue;

    const double t = dt * static_cast<double>(steps);
    filter.predict(nav.c_bn(), sum_dv_n / t, t);
    const StateVector x = filter.update(nav.v_n());
    nav.correct(x.segment<3>(phi), x.segment<3>(dv));
    drift += x.segment<3>(eps);
    bias += x.segment<3>(nabla);
    if (config.keep_history) {
      r.history.push_back({samples[k].t_s, filter.covariance().diagonal().cwiseSqrt()});
    }
    sum_dv_n.setZero();
    steps = 0;
  }

  r.attitude = euler_from_dcm(nav.c_bn());
  const Matrix3d j = euler_misalignment_jacobian(r.attitude);
  const Matrix3d p_euler = j * filter.covariance().block<3, 3>(phi, phi) * j.transpose();
  r.sigma = {std::sqrt(p_euler(0, 0)), std::sqrt(p_euler(1, 1)), std::sqrt(p_euler(2, 2))};
  r.gyro_drift = drift;
  r.accel_bias = bias;
  r.slope_indicator = wrap_pi(r.attitude.heading - r.analytic_heading);
  r.slope_indicator_sigma = slope_indicator_sigma(config, r.duration_s, site);
  return r;
}

}  // namespace alignment
