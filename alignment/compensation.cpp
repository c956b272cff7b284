#include "alignment/compensation.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <Eigen/SVD>

namespace alignment {

BiasBins::BiasBins(CalibrationArgument argument, const CalibrationBinning& binning)
    : argument_(argument), binning_(binning) {}

Status BiasBins::add(std::span<const ImuSample> samples, double interval_s,
                     const Eigen::Vector3d& specific_force_b, const ImuCompensation& known) {
  if (!(interval_s > 0.0) || !(binning_.width > 0.0)) return Status::invalid_config;
  Status status = Status::ok;
  const std::optional<SensorCorrection> triad =
      known.accel_triad ? std::optional(SensorCorrection(*known.accel_triad)) : std::nullopt;
  for (const ImuSample& sample : samples) {
    const double x = argument_ == CalibrationArgument::temperature ? sample.temp_c : sample.t_s;
    const Eigen::Vector3d f = sample.dv / interval_s;
    const Eigen::Vector3d error =
        (triad ? (*triad)(f) : f) - specific_force_b - temperature_bias(known, sample.temp_c);
    if (!std::isfinite(x) || !error.allFinite()) {
      status = Status::non_finite;
      continue;
    }
    Bin& bin = bins_[std::llround(x / binning_.width)];
    ++bin.count;
    bin.argument_sum += x;
    bin.error_sum += error;
  }
  return status;
}

void BiasBins::add_bin(const Bin& bin) {
  if (bin.count == 0) return;
  const double mean = bin.argument_sum / static_cast<double>(bin.count);
  Bin& into = bins_[std::llround(mean / binning_.width)];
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

AxisFits BiasBins::fit() const {
  AxisFits result;
  if (!(binning_.width > 0.0)) {
    result.status = Status::invalid_config;
    return result;
  }
  std::vector<double> x;
  std::array<std::vector<double>, 3> y;
  means(x, y);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    result.axes[axis] = fit_cubic(x, y[axis]);
    if (result.status == Status::ok) result.status = result.axes[axis].status;
  }
  return result;
}

SharedShapeFit fit_shared_shape(std::span<const double> x,
                                const std::array<std::vector<double>, 3>& y) {
  SharedShapeFit result;
  const auto n = static_cast<Eigen::Index>(x.size());
  if (n < 4 || y[0].size() != x.size() || y[1].size() != x.size() || y[2].size() != x.size()) {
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
  return result;
}

AxisFits fit_accel_bias(std::span<const CalibrationRecord> records, CalibrationArgument argument,
                        const ImuCompensation& known, const CalibrationBinning& binning) {
  BiasBins bins(argument, binning);
  for (const CalibrationRecord& record : records) {
    const std::span<const ImuSample> s = record.samples;
    if (s.size() < 2) continue;
    const double interval = (s.back().t_s - s.front().t_s) / static_cast<double>(s.size() - 1);
    if (const Status status = bins.add(s, interval, record.specific_force_b, known);
        status != Status::ok) {
      AxisFits failed;
      failed.status = status;
      return failed;
    }
  }
  return bins.fit();
}

Eigen::Vector3d temperature_bias(const ImuCompensation& c, double temp_c) {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  if (!c.temperature) return bias;
  for (std::size_t axis = 0; axis < 3; ++axis)
    bias(static_cast<Eigen::Index>(axis)) = (*c.temperature)[axis](temp_c);
  return bias;
}

void compensate(std::span<ImuSample> samples, const ImuCompensation& c,
                const std::optional<WarmupArgument>& slope) {
  if (samples.size() < 2) return;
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
  if (c.temperature) {
    for (ImuSample& s : samples)
      s.dv -= temperature_bias(c, s.temp_c) * interval;
  }
  if (c.slope && slope) {
    const double u0 = slope->at_power_on.mid();
    for (ImuSample& s : samples)
      s.dv -= c.slope->bias(c.slope->left_after(u0, s.t_s), slope->ambient_c) * interval;
  }
}

}  // namespace alignment
