#include "alignment/compensation.hpp"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

using alignment::Status;

constexpr std::array<double, 4> known{2e-3, -3e-5, 4e-7, -5e-9};

double cubic(const std::array<double, 4>& k, double x) {
  return k[0] + k[1] * x + k[2] * x * x + k[3] * x * x * x;
}

std::vector<double> range(double from, double to, double step) {
  std::vector<double> v;
  for (double x = from; x <= to + 1e-9; x += step)
    v.push_back(x);
  return v;
}

TEST(CubicFit, RecoversKnownCoefficientsFromExactData) {
  const auto x = range(-40.0, 60.0, 0.5);
  std::vector<double> y;
  for (double t : x)
    y.push_back(cubic(known, t));
  const auto fit = alignment::fit_cubic(x, y);
  ASSERT_EQ(fit.status, Status::ok);
  // Scaled to [-1, 1] the design matrix has a condition of ~10, so the coefficients carry
  // ~1e-15 relative error; the expansion back to powers of x (|c| = 10, s = 50) costs a few
  // more digits on the small high-order terms: 1e-9 relative is ample.
  for (std::size_t j = 0; j < 4; ++j)
    EXPECT_NEAR(fit.cubic.k[j], known[j], 1e-9 * std::abs(known[j]));
  EXPECT_LT(fit.condition, 100.0);
  EXPECT_LT(fit.cubic.max_residual, 1e-15);
  EXPECT_EQ(fit.cubic.points, x.size());
  EXPECT_DOUBLE_EQ(fit.cubic.x_min, -40.0);
  EXPECT_DOUBLE_EQ(fit.cubic.x_max, 60.0);
}

TEST(CubicFit, ResidualsAreTheNoiseOfTheData) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-5);
  const auto x = range(-40.0, 60.0, 0.05);
  std::vector<double> y;
  for (double t : x)
    y.push_back(cubic(known, t) + noise(rng));
  const auto fit = alignment::fit_cubic(x, y);
  ASSERT_EQ(fit.status, Status::ok);
  // 2001 points: the rms of the residuals estimates sigma to sqrt(1 / 2n) = 1.6 %; 5 % is 3 sigma.
  EXPECT_NEAR(fit.cubic.rms_residual, 1e-5, 0.05e-5);
  // The fitted curve is within a few sigma / sqrt(n / 4) of the truth everywhere.
  for (double t : {-40.0, 0.0, 25.0, 60.0})
    EXPECT_NEAR(fit.cubic(t), cubic(known, t), 2e-6);
}

TEST(CubicFit, RefusesFewerThanFourDistinctTemperatures) {
  std::vector<double> x;
  std::vector<double> y;
  for (int i = 0; i < 300; ++i) {
    x.push_back(20.0 + 10.0 * (i % 3));
    y.push_back(1e-3);
  }
  EXPECT_EQ(alignment::fit_cubic(x, y).status, Status::too_few_distinct);
}

TEST(CubicFit, RefusesAbscissaeThatCollapseToTwoPoints) {
  // Four distinct temperatures, three of them within 2e-7 deg C: a cubic through them is set
  // by rounding, and the condition check must say so.
  const std::vector<double> x{0.0, 50.0, 50.0 + 1e-7, 50.0 + 2e-7};
  const std::vector<double> y{0.0, 1.0, 1.0, 1.0};
  const auto fit = alignment::fit_cubic(x, y);
  EXPECT_EQ(fit.status, Status::ill_conditioned);
  EXPECT_GT(fit.condition, alignment::max_fit_condition);
}

TEST(CubicFit, RefusesNonFiniteAndMismatchedInput) {
  std::vector<double> x = range(0.0, 10.0, 1.0);
  std::vector<double> y(x.size(), 0.0);
  y[4] = std::nan("");
  EXPECT_EQ(alignment::fit_cubic(x, y).status, Status::non_finite);
  y.pop_back();
  EXPECT_EQ(alignment::fit_cubic(x, y).status, Status::empty_input);
  EXPECT_EQ(alignment::fit_cubic({}, {}).status, Status::empty_input);
}

TEST(CubicFit, HoldsItsEndValuesOutsideTheFittedRange) {
  const auto x = range(0.0, 10.0, 1.0);
  std::vector<double> y;
  for (double t : x)
    y.push_back(cubic(known, t));
  const auto fit = alignment::fit_cubic(x, y);
  ASSERT_EQ(fit.status, Status::ok);
  EXPECT_DOUBLE_EQ(fit.cubic(-30.0), fit.cubic(0.0));
  EXPECT_DOUBLE_EQ(fit.cubic(99.0), fit.cubic(10.0));
}

alignment::Cubic exact_cubic(const std::array<double, 4>& k, double lo, double hi) {
  std::vector<double> x = range(lo, hi, (hi - lo) / 50.0);
  std::vector<double> y;
  for (double t : x)
    y.push_back(cubic(k, t));
  return alignment::fit_cubic(x, y).cubic;
}

TEST(Compensation, RemovesThePredictedTemperatureAndSlopeBias) {
  alignment::ImuCompensation c;
  c.temperature = {exact_cubic(known, -40, 60), exact_cubic({0, 1e-4, 0, 0}, -40, 60),
                   exact_cubic({-1e-3, 0, 0, 0}, -40, 60)};
  alignment::WarmupCompensation w;
  w.thermal = {400.0, 900.0};
  w.axes = {exact_cubic({0, 0, 0, 0}, 0, 1), exact_cubic({0, 2e-4, -3e-5, 0}, 0, 1),
            exact_cubic({0, 0, 0, 0}, 0, 1)};
  w.ambient_k[1] = {1e-6, 0.0, 0.0};
  w.ambient_ref_c = 20.0;
  w.ambient_min_c = 0.0;
  w.ambient_max_c = 40.0;
  c.slope = w;
  // A cold start at 10 deg C: all of its warm-up left at power-on, decaying with 400 s.
  const alignment::WarmupArgument argument{{1.0, 1.0}, 10.0};
  const double dt = 0.005;
  std::vector<alignment::ImuSample> samples(400);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    auto& s = samples[i];
    s.t_s = dt * static_cast<double>(i + 1);
    s.temp_c = 10.0 + 2.0 * static_cast<double>(i) / 400.0;
    const double u = std::exp(-s.t_s / 400.0);
    s.dv = Eigen::Vector3d(cubic(known, s.temp_c),
                           1e-4 * s.temp_c + (2e-4 - 10.0 * 1e-6) * u - 3e-5 * u * u, -1e-3) *
           dt;
  }
  alignment::compensate(samples, c, argument);
  for (const auto& s : samples)
    EXPECT_LT(s.dv.norm(), 1e-15) << s.t_s;
}

TEST(Compensation, LeavesEq16OutWithoutAnArgument) {
  alignment::ImuCompensation c;
  alignment::WarmupCompensation w;
  w.thermal = {400.0, 900.0};
  w.axes = {exact_cubic({0, 1e-4, 0, 0}, 0, 1), exact_cubic({0, 1e-4, 0, 0}, 0, 1),
            exact_cubic({0, 1e-4, 0, 0}, 0, 1)};
  c.slope = w;
  std::vector<alignment::ImuSample> samples(10);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].t_s = 0.005 * static_cast<double>(i + 1);
    samples[i].dv = {1.0, 2.0, 3.0};
  }
  alignment::compensate(samples, c);
  for (const auto& s : samples)
    EXPECT_EQ(s.dv, Eigen::Vector3d(1.0, 2.0, 3.0));
}

TEST(Compensation, FindsTheSharedShapeOfThreeAxes) {
  // Means g_k s(x) plus a level per axis: the shared-shape fit finds the shape and the gains.
  const Eigen::Vector3d gain(1.3, -1.0, 2.0);
  const Eigen::Vector3d level(5e-5, -2e-5, 1e-5);
  const auto shape = [](double x) { return -1e-3 * std::pow(x, 1.2); };
  std::vector<double> x;
  std::array<std::vector<double>, 3> y;
  for (int i = 1; i <= 100; ++i) {
    x.push_back(0.01 * i);
    for (Eigen::Index k = 0; k < 3; ++k)
      y[static_cast<std::size_t>(k)].push_back(level(k) + gain(k) * shape(x.back()));
  }
  const alignment::SharedShapeFit shared = alignment::fit_shared_shape(x, y);
  ASSERT_EQ(shared.status, Status::ok);
  for (Eigen::Index k = 0; k < 3; ++k) {
    // A cubic through x^1.2 over 0.01..1 misses it by about 0.1 % of its range: 1e-6 of the
    // 1e-3 shape, times the gain.
    EXPECT_NEAR(shared.gain(k) * (shared.shape(0.9) - shared.shape(0.1)),
                gain(k) * (shape(0.9) - shape(0.1)), 2e-6 * std::abs(gain(k)))
        << k;
    EXPECT_LT(shared.rms_residual(k), 1.5e-6 * std::abs(gain(k))) << k;
  }
  EXPECT_EQ(alignment::fit_shared_shape(std::span(x).first(3), y).status, Status::too_few_distinct);
}

TEST(Compensation, BinsRecordsByTimeSincePowerOn) {
  std::vector<alignment::ImuSample> samples(1000);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].t_s = 0.01 * static_cast<double>(i + 1);
    samples[i].dv = Eigen::Vector3d(1e-3 * samples[i].t_s, 0.0, 0.0) * 0.01;
  }
  alignment::BiasBins bins(alignment::CalibrationArgument::time_since_power_on, {1.0, 50});
  ASSERT_EQ(bins.add(samples, 0.01, Eigen::Vector3d::Zero(), {}), Status::ok);
  std::vector<double> x;
  std::array<std::vector<double>, 3> y;
  bins.means(x, y);
  ASSERT_EQ(x.size(), 10U);  // 0.5 to 10.5 s, each bin of 100 samples (the first half of one)
  for (std::size_t i = 0; i < x.size(); ++i)
    EXPECT_NEAR(y[0][i], 1e-3 * x[i], 1e-12) << i;
}

TEST(Compensation, LeavesSamplesAloneWithoutModels) {
  std::vector<alignment::ImuSample> samples(3);
  samples[0].dv = {1, 2, 3};
  alignment::compensate(samples, {});
  EXPECT_EQ(samples[0].dv, Eigen::Vector3d(1, 2, 3));
}

}  // namespace
