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
  c.slope = {exact_cubic({0, 0, 0, 0}, 0, 3), exact_cubic({0, 2e-4, -3e-5, 0}, 0, 3),
             exact_cubic({0, 0, 0, 0}, 0, 3)};
  const double air_c = 20.0;  // the IMU starts at the air's temperature, as after a soak
  const double dt = 0.005;
  std::vector<alignment::ImuSample> samples(400);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    auto& s = samples[i];
    s.t_s = dt * static_cast<double>(i + 1);
    s.temp_c = air_c + 2.0 * static_cast<double>(i) / 400.0;
    const double rise = s.temp_c - air_c;
    s.dv = Eigen::Vector3d(cubic(known, s.temp_c),
                           1e-4 * s.temp_c + 2e-4 * rise - 3e-5 * rise * rise, -1e-3) *
           dt;
  }
  EXPECT_EQ(alignment::compensate(samples, c, air_c), alignment::SlopeUse::applied);
  for (const auto& s : samples)
    EXPECT_LT(s.dv.norm(), 1e-15) << s.t_s;
}

TEST(Compensation, AppliesEq16OnlyInsideItsDomain) {
  alignment::ImuCompensation c;
  c.slope = {exact_cubic({1e-4, -1e-4, 0, 0}, 0, 1), exact_cubic({1e-4, -1e-4, 0, 0}, 0, 1),
             exact_cubic({1e-4, -1e-4, 0, 0}, 0, 1)};
  c.slope_air_min_c = 0.0;
  c.slope_air_max_c = 40.0;
  using alignment::SlopeUse;
  // The first sample's rise above the air decides for the whole window.
  EXPECT_EQ(alignment::slope_use(c, 20.0, 20.0), SlopeUse::applied);
  EXPECT_EQ(alignment::slope_use(c, 20.0 - 0.5 * alignment::slope_argument_margin_c, 20.0),
            SlopeUse::applied);
  EXPECT_EQ(alignment::slope_use(c, 20.9, 20.0), SlopeUse::applied);
  EXPECT_EQ(alignment::slope_use(c, 21.01, 20.0), SlopeUse::already_warm);
  EXPECT_EQ(alignment::slope_use(c, 19.9, 20.0), SlopeUse::below_range);
  EXPECT_EQ(alignment::slope_use(c, -9.0, -10.0), SlopeUse::air_outside);
  EXPECT_EQ(alignment::slope_use(c, 41.0, 41.0), SlopeUse::air_outside);
  EXPECT_EQ(alignment::slope_use({}, 20.0, 20.0), SlopeUse::no_set);
  EXPECT_NE(std::string(alignment::describe(SlopeUse::already_warm)), "");

  // Outside, the slope part corrects nothing (the temperature part would still apply).
  std::vector<alignment::ImuSample> samples(10);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    samples[i].t_s = 0.005 * static_cast<double>(i + 1);
    samples[i].temp_c = 21.5;
    samples[i].dv = {1.0, 2.0, 3.0};
  }
  EXPECT_EQ(alignment::compensate(samples, c, 20.0), SlopeUse::already_warm);
  for (const auto& s : samples)
    EXPECT_EQ(s.dv, Eigen::Vector3d(1.0, 2.0, 3.0));
}

TEST(Compensation, Eq16IsFittedRelativeToTheWarmStateWithAndWithoutASharedShape) {
  // Records whose error against the rise above the air is g_k * s(x) plus a level per axis:
  // the per-axis fit and the shared-shape fit both find the shape, and both are zero at the
  // warm end of the range (the level is eq. 15's, not eq. 16's).
  const Eigen::Vector3d gain(1.3, -1.0, 2.0);
  const Eigen::Vector3d level(5e-5, -2e-5, 1e-5);
  const auto shape = [](double x) { return -1e-3 * std::pow(1.0 - x, 1.2); };
  std::vector<alignment::ImuSample> samples;
  const double dt = 0.005;
  // A rise with a 300 s lag over 2000 s, so that every 0.01 deg C bin has its 200 samples.
  for (int i = 0; i < 400000; ++i) {
    alignment::ImuSample s;
    s.t_s = dt * (i + 1);
    s.temp_c = 10.0 + 0.96 * (1.0 - std::exp(-s.t_s / 300.0));
    const double x = s.temp_c - 10.0;
    s.dv = (level + gain * shape(x)) * dt;
    samples.push_back(s);
  }
  alignment::BiasBins bins(alignment::CalibrationArgument::rise_above_air);
  ASSERT_EQ(bins.add(samples, dt, Eigen::Vector3d::Zero(), {}, 10.0), Status::ok);
  const alignment::AxisFits fits = bins.fit();
  ASSERT_EQ(fits.status, Status::ok);
  const alignment::SharedShapeFit shared = bins.fit_shared_shape();
  ASSERT_EQ(shared.status, Status::ok);
  for (std::size_t k = 0; k < 3; ++k) {
    const alignment::Cubic& c = fits.axes[k].cubic;
    EXPECT_NEAR(c(c.x_max), 0.0, 1e-18) << k;
    // A cubic through (1 - x)^1.2 leaves a few 1e-7 of the 1e-3 shape (times the gain).
    const auto i = static_cast<Eigen::Index>(k);
    EXPECT_NEAR(c(0.1) - c(0.9), gain(i) * (shape(0.1) - shape(0.9)), 2e-6) << k;
    EXPECT_NEAR(shared.gain(i) * (shared.shape(0.1) - shared.shape(0.9)),
                gain(i) * (shape(0.1) - shape(0.9)), 2e-6)
        << k;
    EXPECT_LT(shared.rms_residual(i), 2e-6) << k;
  }
  EXPECT_NEAR(shared.shape(shared.shape.x_max), 0.0, 1e-18);
}

TEST(Compensation, LeavesSamplesAloneWithoutModels) {
  std::vector<alignment::ImuSample> samples(3);
  samples[0].dv = {1, 2, 3};
  alignment::compensate(samples, {}, 20.0);
  EXPECT_EQ(samples[0].dv, Eigen::Vector3d(1, 2, 3));
}

}  // namespace
