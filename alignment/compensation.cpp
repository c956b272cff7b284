#include "alignment/compensation.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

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

BiasBins::BiasBins(CalibrationArgument argument, const CalibrationBinning& binning)
    : argument_(argument), binning_(binning) {}

Status BiasBins::add(std::span<const ImuSample> samples, double interval_s,
                     const Eigen::Vector3d& specific_force_b, const ImuCompensation& known,
                     double air_c) {
  if (!(interval_s > 0.0) || !(binning_.width_c > 0.0)) return Status::invalid_config;
  Status status = Status::ok;
  const std::optional<SensorCorrection> triad =
      known.accel_triad ? std::optional(SensorCorrection(*known.accel_triad)) : std::nullopt;
  for (const ImuSample& sample : samples) {
    const double x =
        argument_ == CalibrationArgument::temperature ? sample.temp_c : sample.temp_c - air_c;
    const Eigen::Vector3d f = sample.dv / interval_s;
    const Eigen::Vector3d error =
        (triad ? (*triad)(f) : f) - specific_force_b - predicted_bias(known, sample.temp_c, air_c);
    if (!std::isfinite(x) || !error.allFinite()) {
      status = Status::non_finite;
      continue;
    }
    Bin& bin = bins_[std::llround(x / binning_.width_c)];
    ++bin.count;
    bin.argument_sum += x;
    bin.error_sum += error;
  }
  return status;
}

void BiasBins::add_bin(const Bin& bin) {
  if (bin.count == 0) return;
  const double mean = bin.argument_sum / static_cast<double>(bin.count);
  Bin& into = bins_[std::llround(mean / binning_.width_c)];
  into.count += bin.count;
  into.argument_sum += bin.argument_sum;
  into.error_sum += bin.error_sum;
}

void BiasBins::means(std::vector<double>& x, std::array<std::vector<double>, 3>& y) const {
  for (const auto& [key, bin] : bins_) {
    if (bin.count < binning_.min_samples) continue;
    const auto n = static_cast<double>(bin.count);
    x.push_back(bin.argument_sum / n);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      y[axis].push_back(bin.error_sum(static_cast<Eigen::Index>(axis)) / n);
    }
  }
}

namespace {

// Eq. 16 is the warm-up relative to the warm state: its cubic is zero at the warm end.
void zero_at_warm_end(Cubic& c) {
  c.k[0] -= c(c.x_max);
}

}  // namespace

AxisFits BiasBins::fit() const {
  AxisFits result;
  if (!(binning_.width_c > 0.0)) {
    result.status = Status::invalid_config;
    return result;
  }
  std::vector<double> x;
  std::array<std::vector<double>, 3> y;
  means(x, y);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    result.axes[axis] = fit_cubic(x, y[axis]);
    if (result.status == Status::ok) result.status = result.axes[axis].status;
    if (argument_ == CalibrationArgument::rise_above_air && result.axes[axis].status == Status::ok)
      zero_at_warm_end(result.axes[axis].cubic);
  }
  return result;
}

SharedShapeFit BiasBins::fit_shared_shape() const {
  SharedShapeFit result;
  std::vector<double> x;
  std::array<std::vector<double>, 3> y;
  means(x, y);
  const auto n = static_cast<Eigen::Index>(x.size());
  if (n < 4) {
    result.status = Status::too_few_distinct;
    return result;
  }
  Eigen::MatrixXd centred(n, 3);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    for (Eigen::Index i = 0; i < n; ++i)
      centred(i, axis) = y[static_cast<std::size_t>(axis)][static_cast<std::size_t>(i)];
    mean(axis) = centred.col(axis).mean();
    centred.col(axis).array() -= mean(axis);
  }
  // The best rank-one approximation of the centred means: shape (left vector times the singular
  // value) times gains (right vector, unit norm).
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd shape = svd.matrixU().col(0) * svd.singularValues()(0);
  result.gain = svd.matrixV().col(0);
  const std::vector<double> s(shape.data(), shape.data() + n);
  const CubicFit cubic = fit_cubic(x, s);
  result.status = cubic.status;
  if (cubic.status != Status::ok) return result;
  result.shape = cubic.cubic;
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    double sq = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double model =
          mean(axis) + result.gain(axis) * result.shape(x[static_cast<std::size_t>(i)]);
      const double r = model - y[static_cast<std::size_t>(axis)][static_cast<std::size_t>(i)];
      sq += r * r;
    }
    result.rms_residual(axis) = std::sqrt(sq / static_cast<double>(n));
  }
  if (argument_ == CalibrationArgument::rise_above_air) zero_at_warm_end(result.shape);
  return result;
}

AxisFits fit_accel_bias(std::span<const CalibrationRecord> records, CalibrationArgument argument,
                        const ImuCompensation& known, const CalibrationBinning& binning) {
  BiasBins bins(argument, binning);
  for (const CalibrationRecord& record : records) {
    const std::span<const ImuSample> s = record.samples;
    if (s.size() < 2) continue;
    const double interval = (s.back().t_s - s.front().t_s) / static_cast<double>(s.size() - 1);
    if (const Status status =
            bins.add(s, interval, record.specific_force_b, known, record.air_temp_c);
        status != Status::ok) {
      AxisFits failed;
      failed.status = status;
      return failed;
    }
  }
  return bins.fit();
}

const char* describe(SlopeUse use) noexcept {
  switch (use) {
    case SlopeUse::applied:
    case SlopeUse::no_set:
      return "";
    case SlopeUse::already_warm:
      return "eq. 16 not applied: the IMU started above the fitted rise over the air (already "
             "warm)";
    case SlopeUse::below_range:
      return "eq. 16 not applied: the IMU started colder than the fitted rise over the air";
    case SlopeUse::air_outside:
      return "eq. 16 not applied: the chamber air is outside the air the set was fitted in";
  }
  return "";
}

SlopeUse slope_use(const ImuCompensation& c, double first_temp_c, double air_c) {
  if (!c.slope) return SlopeUse::no_set;
  if (!(air_c >= c.slope_air_min_c && air_c <= c.slope_air_max_c)) return SlopeUse::air_outside;
  const Cubic& any = (*c.slope)[0];
  const double rise = first_temp_c - air_c;
  if (rise > any.x_max) return SlopeUse::already_warm;
  if (!(rise >= any.x_min - slope_argument_margin_c)) return SlopeUse::below_range;
  return SlopeUse::applied;
}

Eigen::Vector3d predicted_bias(const ImuCompensation& c, double temp_c, double air_c, bool slope) {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const auto i = static_cast<Eigen::Index>(axis);
    if (c.temperature) bias(i) += (*c.temperature)[axis](temp_c);
    if (slope && c.slope) bias(i) += (*c.slope)[axis](temp_c - air_c);
  }
  return bias;
}

SlopeUse compensate(std::span<ImuSample> samples, const ImuCompensation& c, double air_c) {
  if (samples.empty()) return c.slope ? SlopeUse::below_range : SlopeUse::no_set;
  const SlopeUse use = slope_use(c, samples.front().temp_c, air_c);
  if (samples.size() < 2) return use;
  const double interval =
      (samples.back().t_s - samples.front().t_s) / static_cast<double>(samples.size() - 1);
  if (c.gyro_triad) {
    const SensorCorrection gyro(*c.gyro_triad);
    for (ImuSample& s : samples)
      s.dtheta = gyro(s.dtheta / interval) * interval;
  }
  if (c.accel_triad) {
    const SensorCorrection accel(*c.accel_triad);
    for (ImuSample& s : samples)
      s.dv = accel(s.dv / interval) * interval;
  }
  if (!c.temperature && !c.slope) return use;
  const bool slope = use == SlopeUse::applied;
  for (ImuSample& s : samples)
    s.dv -= predicted_bias(c, s.temp_c, air_c, slope) * interval;
  return use;
}

}  // namespace alignment
