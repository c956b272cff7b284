#include "alignment/sensor_model.hpp"

#include <cmath>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "alignment/compensation.hpp"

namespace alignment {

Eigen::Vector3d correct(const SensorModel& model, const Eigen::Vector3d& measured) {
  const Eigen::Matrix3d a = Eigen::Matrix3d::Identity() + model.k;
  return a.partialPivLu().solve(measured - model.bias);
}

SensorCorrection::SensorCorrection(const SensorModel& model) : bias_(model.bias) {
  const Eigen::Matrix3d a = Eigen::Matrix3d::Identity() + model.k;
  a.computeInverseWithCheck(inverse_, valid_);
  if (!valid_) inverse_.setConstant(std::numeric_limits<double>::quiet_NaN());
}

SensorFit fit_sensor_model(std::span<const SensorObservation> observations) {
  SensorFit fit;
  fit.observations = observations.size();
  if (observations.size() < 4) {
    fit.status = Status::too_few_distinct;
    return fit;
  }
  for (const SensorObservation& o : observations) {
    if (!o.truth.allFinite() || !o.measured.allFinite() || !std::isfinite(o.sigma)) {
      fit.status = Status::non_finite;
      return fit;
    }
  }
  for (const SensorObservation& o : observations) {
    if (!(o.sigma > 0.0)) {
      fit.status = Status::invalid_config;
      return fit;
    }
  }

  // Weighted rows: row and right-hand side divided by the observation's sigma. The right-hand
  // side is measured - truth, so the unknowns are the small errors themselves.
  const auto n = static_cast<Eigen::Index>(observations.size());
  Eigen::MatrixXd a(n, 4);  // dynamic columns: JacobiSVD gives thin U and V only then
  Eigen::MatrixXd b(n, 3);
  for (Eigen::Index r = 0; r < n; ++r) {
    const SensorObservation& o = observations[static_cast<std::size_t>(r)];
    const double w = 1.0 / o.sigma;
    a(r, 0) = w;
    a.block<1, 3>(r, 1) = w * o.truth.transpose();
    b.row(r) = w * (o.measured - o.truth).transpose();
  }
  // Columns scaled to unit norm, so that the condition number measures the geometry of the
  // positions and not the units of the input (1 against 9.8 m/s^2 or 0.17 rad/s).
  const Eigen::Vector4d norms = a.colwise().norm().transpose();
  if (!(norms.minCoeff() > 0.0)) {  // an input axis never excited: rank < 4
    fit.status = Status::ill_conditioned;
    fit.condition = std::numeric_limits<double>::infinity();
    return fit;
  }
  const Eigen::Vector4d scale = norms.cwiseInverse();
  const Eigen::MatrixXd as = a * scale.asDiagonal();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(as, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector4d sv = svd.singularValues();
  fit.condition = sv(0) / sv(3);
  if (!(fit.condition <= max_fit_condition)) {
    fit.status = Status::ill_conditioned;
    return fit;
  }
  // x = D z with as z = b; the covariance (A^T W A)^-1 = D V S^-2 V^T D.
  const Eigen::Matrix<double, 4, 3> x = scale.asDiagonal() * svd.solve(b);
  const Eigen::Matrix4d vs = svd.matrixV() * sv.cwiseInverse().asDiagonal();
  const Eigen::Matrix4d cov = scale.asDiagonal() * (vs * vs.transpose()) * scale.asDiagonal();
  const Eigen::Vector4d sigma = cov.diagonal().cwiseSqrt();
  for (Eigen::Index i = 0; i < 3; ++i) {
    fit.model.bias(i) = x(0, i);
    fit.model.k.row(i) = x.block<3, 1>(1, i).transpose();
    fit.bias_sigma(i) = sigma(0);
    fit.k_sigma.row(i) = sigma.tail<3>().transpose();
  }

  double chi2 = 0.0;
  Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
  fit.residuals.reserve(observations.size());
  for (const SensorObservation& o : observations) {
    const Eigen::Vector3d predicted = fit.model.bias + o.truth + fit.model.k * o.truth;
    const Eigen::Vector3d r = o.measured - predicted;
    fit.residuals.push_back(r);
    sum_sq += r.cwiseAbs2();
    fit.max_residual = fit.max_residual.cwiseMax(r.cwiseAbs());
    chi2 += r.squaredNorm() / (o.sigma * o.sigma);
  }
  fit.rms_residual = (sum_sq / static_cast<double>(n)).cwiseSqrt();
  const auto dof = static_cast<double>(3 * (n - 4));
  fit.chi2_per_dof = dof > 0.0 ? chi2 / dof : std::numeric_limits<double>::quiet_NaN();
  return fit;
}

}  // namespace alignment
