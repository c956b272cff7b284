#include "alignment/strapdown.hpp"

#include "alignment/attitude.hpp"

namespace alignment {
namespace {

/// The two-sample coning and sculling terms' 1/12, as a product: a division per term and sample
/// was a tenth of the update's time.
constexpr double twelfth = 1.0 / 12.0;

}  // namespace

Strapdown::Strapdown(const Site& site, const Eigen::Quaterniond& q_bn)
    : omega_ie_n_(earth_rate_n(site)),
      gravity_n_(-static_specific_force_n(site)),
      q_bn_(q_bn.normalized()) {}

void Strapdown::update(const Eigen::Vector3d& dtheta, const Eigen::Vector3d& dv, double dt) {
  if (dt != q_nn_dt_) {
    q_nn_ = quaternion_from_rotation_vector(-omega_ie_n_ * dt);
    q_nn_dt_ = dt;
  }
  // Velocity first, with the attitude at the start of the interval.
  const Eigen::Vector3d sculling =
      0.5 * dtheta.cross(dv) + (prev_dtheta_.cross(dv) + prev_dv_.cross(dtheta)) * twelfth;
  // The navigation frame turns by zeta = omega_ie^n dt over the interval: -zeta x dv_n / 2.
  const Eigen::Vector3d dv_b_n = q_bn_ * (dv + sculling);
  const Eigen::Vector3d dv_n = dv_b_n - 0.5 * (omega_ie_n_ * dt).cross(dv_b_n);
  v_n_ += dv_n + (gravity_n_ - 2.0 * omega_ie_n_.cross(v_n_)) * dt;

  const Eigen::Vector3d coning = prev_dtheta_.cross(dtheta) * twelfth;
  q_bn_ = q_nn_ * q_bn_ * quaternion_from_rotation_vector(dtheta + coning);
  // A product of unit quaternions leaves the unit norm by rounding alone (1e-16 a step): one
  // Newton step of 1/sqrt(|q|^2) restores it to (|q|^2 - 1)^2 without the square root and the
  // division that otherwise sit on the attitude's dependency chain, sample after sample.
  q_bn_.coeffs() *= 0.5 * (3.0 - q_bn_.squaredNorm());
  prev_dtheta_ = dtheta;
  prev_dv_ = dv;
}

void Strapdown::correct(const Eigen::Vector3d& phi, const Eigen::Vector3d& dv_n) {
  q_bn_ = (quaternion_from_rotation_vector(phi) * q_bn_).normalized();
  v_n_ -= dv_n;
}

}  // namespace alignment
