#include "alignment/cubic.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

namespace alignment {

double Cubic::operator()(double x) const {
  const double u = std::clamp(x, x_min, x_max);
  return k[0] + u * (k[1] + u * (k[2] + u * k[3]));
}

CubicFit fit_cubic(std::span<const double> x, std::span<const double> y) {
  CubicFit fit;
  if (x.empty() || x.size() != y.size()) {
    fit.status = Status::empty_input;
    return fit;
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
      fit.status = Status::non_finite;
      return fit;
    }
  }
  std::vector<double> sorted(x.begin(), x.end());
  std::sort(sorted.begin(), sorted.end());
  const double lo = sorted.front();
  const double hi = sorted.back();
  // Abscissae closer than 1e-12 of the span are the same point to the scaled fit.
  const double same = 1e-12 * std::max(hi - lo, 1.0);
  std::size_t distinct = 1;
  for (std::size_t i = 1; i < sorted.size(); ++i) {
    if (sorted[i] - sorted[i - 1] > same) ++distinct;
  }
  if (distinct < 4) {
    fit.status = Status::too_few_distinct;
    return fit;
  }

  // Solve on u = (x - c) / s in [-1, 1], where the monomials are well separated.
  const double c = 0.5 * (lo + hi);
  const double s = 0.5 * (hi - lo);
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::MatrixXd a(n, 4);  // dynamic columns: JacobiSVD gives thin U and V only then
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double u = (x[static_cast<std::size_t>(i)] - c) / s;
    a.row(i) << 1.0, u, u * u, u * u * u;
    b(i) = y[static_cast<std::size_t>(i)];
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::Vector4d sv = svd.singularValues();
  fit.condition = sv(0) / sv(3);
  if (!(fit.condition <= max_fit_condition)) {
    fit.status = Status::ill_conditioned;
    return fit;
  }
  const Eigen::Vector4d q = svd.solve(b);

  // Back to powers of x: sum_j q_j ((x - c) / s)^j, expanded binomially.
  std::array<double, 4> k{};
  for (int j = 0; j < 4; ++j) {
    const double qj = q(j) / std::pow(s, j);
    double binomial = 1.0;
    for (int m = 0; m <= j; ++m) {
      // term C(j, m) x^m (-c)^(j - m)
      k[static_cast<std::size_t>(m)] += qj * binomial * std::pow(-c, j - m);
      binomial = binomial * (j - m) / (m + 1);
    }
  }
  fit.cubic.k = k;
  fit.cubic.x_min = lo;
  fit.cubic.x_max = hi;
  fit.cubic.points = x.size();
  const Eigen::VectorXd residual = a * q - b;
  fit.cubic.rms_residual = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  fit.cubic.max_residual = residual.cwiseAbs().maxCoeff();
  return fit;
}

}  // namespace alignment
