#include "alignment/sensor_model.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/compensation.hpp"
#include "alignment/earth.hpp"
#include "alignment/units.hpp"

namespace {

using alignment::SensorFit;
using alignment::SensorModel;
using alignment::SensorObservation;
using alignment::Status;

// A navigation-grade accelerometer triad: bias 20 ug, scale ~30 ppm, misalignments
// 1e-5..1e-4 rad.
SensorModel accel_truth() {
  SensorModel m;
  m.bias << 20e-6 * alignment::g0, -15e-6 * alignment::g0, 25e-6 * alignment::g0;
  m.k << 30e-6, 5e-5, -2e-5,  //
      -8e-5, -25e-6, 1e-5,    //
      3e-5, 1e-4, 35e-6;
  return m;
}

// A navigation-grade gyro triad: bias ~0.01 deg/h, scale ~10 ppm, misalignments 1e-5..5e-5 rad.
SensorModel gyro_truth() {
  const double dph = alignment::deg / alignment::hour;
  SensorModel m;
  m.bias << 0.01 * dph, -0.008 * dph, 0.012 * dph;
  m.k << 10e-6, 2e-5, -1e-5,  //
      -3e-5, -12e-6, 4e-5,    //
      5e-5, 1e-5, 8e-6;
  return m;
}

// Six positions: each axis up and down, gravity's specific force along it.
std::vector<Eigen::Vector3d> six_positions() {
  std::vector<Eigen::Vector3d> t;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0})
      t.push_back(sign * alignment::g0 * Eigen::Vector3d::Unit(axis));
  }
  return t;
}

// Eighteen: the six plus the twelve with two axes 45 deg from the vertical.
std::vector<Eigen::Vector3d> eighteen_positions() {
  std::vector<Eigen::Vector3d> t = six_positions();
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      for (double si : {1.0, -1.0}) {
        for (double sj : {1.0, -1.0}) {
          t.push_back(alignment::g0 / std::sqrt(2.0) *
                      (si * Eigen::Vector3d::Unit(i) + sj * Eigen::Vector3d::Unit(j)));
        }
      }
    }
  }
  return t;
}

// Twenty-four: the cube's 24 orientations (each axis up at four headings 90 deg apart); gravity
// sees only the six axis-up directions, each four times.
std::vector<Eigen::Vector3d> twenty_four_positions() {
  std::vector<Eigen::Vector3d> t;
  for (int heading = 0; heading < 4; ++heading) {
    for (const Eigen::Vector3d& v : six_positions())
      t.push_back(v);
  }
  return t;
}

// Rate runs of +-10 deg/s about each axis, with the Earth rate of a level IMU at heading 0 at
// latitude 45 deg added (the run's mean: whole turns about a vertical axis average the
// horizontal part, but this test needs only some known truth).
std::vector<Eigen::Vector3d> rate_runs() {
  const double lat = 45.0 * alignment::deg;
  const Eigen::Vector3d earth(0.0, alignment::wgs84::omega_ie * std::cos(lat),
                              alignment::wgs84::omega_ie * std::sin(lat));
  std::vector<Eigen::Vector3d> t;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0})
      t.push_back(sign * 10.0 * alignment::deg * Eigen::Vector3d::Unit(axis) + earth);
  }
  return t;
}

std::vector<SensorObservation> observe(const SensorModel& m,
                                       const std::vector<Eigen::Vector3d>& truths, double sigma,
                                       std::mt19937_64* rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<SensorObservation> obs;
  for (const Eigen::Vector3d& t : truths) {
    SensorObservation o;
    o.truth = t;
    o.measured = m.bias + (Eigen::Matrix3d::Identity() + m.k) * t;
    if (rng != nullptr) {
      for (int i = 0; i < 3; ++i)
        o.measured(i) += noise(*rng);
    }
    o.sigma = sigma;
    obs.push_back(o);
  }
  return obs;
}

// 4 sigma: 12 parameters, each outside 4 sigma with probability 6.3e-5, so a correct fit fails
// with probability ~12 x 6.3e-5 = 8e-4 for a new seed (the seeds here are fixed).
void expect_within_4_sigma(const SensorFit& fit, const SensorModel& truth) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(fit.model.bias(i), truth.bias(i), 4.0 * fit.bias_sigma(i)) << "bias " << i;
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(fit.model.k(i, j), truth.k(i, j), 4.0 * fit.k_sigma(i, j)) << i << "," << j;
  }
}

// Noise of a position's mean: 5 ug (a 20 ug/sqrt(Hz) triad averaged over 16 s).
constexpr double accel_sigma = 5e-6 * alignment::g0;
// Noise of a rate run's mean: 1e-8 rad/s (0.002 deg/h).
constexpr double gyro_sigma = 1e-8;

TEST(SensorModel, ExactDataRecoversTheModel) {
  for (const auto& truths : {six_positions(), eighteen_positions(), twenty_four_positions()}) {
    const SensorModel m = accel_truth();
    const auto obs = observe(m, truths, accel_sigma, nullptr);
    const SensorFit fit = alignment::fit_sensor_model(obs);
    ASSERT_EQ(fit.status, Status::ok);
    // The right-hand side measured - truth is formed in double from values ~10 m/s^2 (rounding
    // 1e-15 m/s^2) and the scaled design's condition is ~2: 1e-12 leaves three digits spare.
    EXPECT_LT((fit.model.bias - m.bias).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((fit.model.k - m.k).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT(fit.max_residual.maxCoeff(), 1e-12);
    EXPECT_LT(fit.condition, 10.0);
    EXPECT_EQ(fit.observations, truths.size());
    EXPECT_EQ(fit.residuals.size(), truths.size());
  }
  const SensorModel g = gyro_truth();
  const SensorFit fit = alignment::fit_sensor_model(observe(g, rate_runs(), gyro_sigma, nullptr));
  ASSERT_EQ(fit.status, Status::ok);
  // Rates ~0.17 rad/s: rounding of measured - truth ~3e-17 rad/s, k to ~2e-16.
  EXPECT_LT((fit.model.bias - g.bias).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((fit.model.k - g.k).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SensorModel, NoisyPositionsRecoverTheModelWithinItsSigmas) {
  std::mt19937_64 rng(17);
  const SensorModel m = accel_truth();
  for (const auto& truths : {six_positions(), eighteen_positions(), twenty_four_positions()}) {
    const SensorFit fit = alignment::fit_sensor_model(observe(m, truths, accel_sigma, &rng));
    ASSERT_EQ(fit.status, Status::ok);
    expect_within_4_sigma(fit, m);
  }
  const SensorModel g = gyro_truth();
  const SensorFit fit = alignment::fit_sensor_model(observe(g, rate_runs(), gyro_sigma, &rng));
  ASSERT_EQ(fit.status, Status::ok);
  expect_within_4_sigma(fit, g);
}

TEST(SensorModel, SigmasFollowTheGeometry) {
  // Six positions: the bias is the mean of the up and down readings of its own axis and of the
  // four others (all six positions), sigma / sqrt(6); k(i, i) and k(i, j) are the half
  // difference of the up and down readings along j: sigma / (sqrt(2) g).
  const SensorFit six =
      alignment::fit_sensor_model(observe(accel_truth(), six_positions(), accel_sigma, nullptr));
  ASSERT_EQ(six.status, Status::ok);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(six.bias_sigma(i), accel_sigma / std::sqrt(6.0), 1e-12 * accel_sigma);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(six.k_sigma(i, j), accel_sigma / (std::sqrt(2.0) * alignment::g0),
                  1e-9 * accel_sigma);
    }
  }
  // Twenty-four is the six repeated four times: every sigma halves.
  const SensorFit many = alignment::fit_sensor_model(
      observe(accel_truth(), twenty_four_positions(), accel_sigma, nullptr));
  ASSERT_EQ(many.status, Status::ok);
  EXPECT_NEAR(many.bias_sigma(0), 0.5 * six.bias_sigma(0), 1e-12 * accel_sigma);
  EXPECT_NEAR(many.k_sigma(1, 2), 0.5 * six.k_sigma(1, 2), 1e-12 * six.k_sigma(1, 2));
}

// The reported sigmas are the spread of the estimates: over 200 seeds the empirical standard
// deviation of each parameter estimates the true one to 1 / sqrt(2 x 199) = 5 %, so 20 % is
// 4 of its sigmas (24 comparisons: a false failure ~24 x 6e-5). The mean chi2 per dof over
// 200 fits of `dof` degrees of freedom each is 1 to sqrt(2 / (200 dof)); the test allows 4 of
// those.
TEST(SensorModel, SigmasAreHonestOverSeeds) {
  struct Case {
    SensorModel model;
    std::vector<Eigen::Vector3d> truths;
    double sigma;
    double dof;
  };
  const std::vector<Case> cases = {
      {accel_truth(), eighteen_positions(), accel_sigma, 3.0 * 14.0},
      {gyro_truth(), rate_runs(), gyro_sigma, 3.0 * 2.0},
  };
  constexpr int seeds = 200;
  for (const Case& c : cases) {
    Eigen::Matrix<double, 4, 3> sum = Eigen::Matrix<double, 4, 3>::Zero();
    Eigen::Matrix<double, 4, 3> sum_sq = Eigen::Matrix<double, 4, 3>::Zero();
    Eigen::Matrix<double, 4, 3> reported = Eigen::Matrix<double, 4, 3>::Zero();
    double chi2 = 0.0;
    for (int seed = 0; seed < seeds; ++seed) {
      std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(seed));
      const SensorFit fit = alignment::fit_sensor_model(observe(c.model, c.truths, c.sigma, &rng));
      ASSERT_EQ(fit.status, Status::ok);
      Eigen::Matrix<double, 4, 3> p;
      p.row(0) = (fit.model.bias - c.model.bias).transpose();
      p.bottomRows<3>() = (fit.model.k - c.model.k).transpose();
      sum += p;
      sum_sq += p.cwiseAbs2();
      reported.row(0) = fit.bias_sigma.transpose();
      reported.bottomRows<3>() = fit.k_sigma.transpose();
      chi2 += fit.chi2_per_dof;
    }
    const Eigen::Matrix<double, 4, 3> mean = sum / seeds;
    const Eigen::Matrix<double, 4, 3> spread =
        ((sum_sq - seeds * mean.cwiseAbs2()) / (seeds - 1)).cwiseSqrt();
    for (int r = 0; r < 4; ++r) {
      for (int col = 0; col < 3; ++col)
        EXPECT_NEAR(spread(r, col) / reported(r, col), 1.0, 0.2) << r << "," << col;
    }
    EXPECT_NEAR(chi2 / seeds, 1.0, 4.0 * std::sqrt(2.0 / (seeds * c.dof)));
  }
}

TEST(SensorModel, ChiSquareIsNanWithoutDegreesOfFreedom) {
  auto obs = observe(accel_truth(), six_positions(), accel_sigma, nullptr);
  obs.resize(4);
  obs[3].truth = Eigen::Vector3d(1.0, 1.0, 1.0).normalized() * alignment::g0;
  obs[3].measured = obs[3].truth;
  const SensorFit fit = alignment::fit_sensor_model(obs);
  ASSERT_EQ(fit.status, Status::ok);
  EXPECT_TRUE(std::isnan(fit.chi2_per_dof));
}

TEST(SensorModel, RefusesTooFewObservations) {
  auto obs = observe(accel_truth(), six_positions(), accel_sigma, nullptr);
  obs.resize(3);
  EXPECT_EQ(alignment::fit_sensor_model(obs).status, Status::too_few_distinct);
  EXPECT_EQ(alignment::fit_sensor_model({}).status, Status::too_few_distinct);
}

TEST(SensorModel, RefusesPositionsThatDoNotSpanThreeDimensions) {
  // Every position with z up: the bias and k(:, z) cannot be told apart, and x, y are never
  // excited.
  std::vector<Eigen::Vector3d> z_up(6, alignment::g0 * Eigen::Vector3d::UnitZ());
  EXPECT_EQ(alignment::fit_sensor_model(observe(accel_truth(), z_up, accel_sigma, nullptr)).status,
            Status::ill_conditioned);
  // Tilted by a few urad about x and y: x and y are excited, but the z column is the offset
  // column to 1e-11 (cos of the tilt), a condition ~1e11, far above max_fit_condition.
  std::vector<Eigen::Vector3d> tilted;
  for (int i = 0; i < 6; ++i) {
    const double a = 1e-6 * (i + 1) * (i % 3 == 0 ? 1.0 : -1.0);
    const double b = 1e-6 * (6 - i) * (i % 2 == 0 ? 1.0 : -1.0);
    tilted.push_back(alignment::g0 * Eigen::Vector3d(a, b, std::sqrt(1.0 - a * a - b * b)));
  }
  const SensorFit fit =
      alignment::fit_sensor_model(observe(accel_truth(), tilted, accel_sigma, nullptr));
  EXPECT_EQ(fit.status, Status::ill_conditioned);
  EXPECT_GT(fit.condition, alignment::max_fit_condition);
}

TEST(SensorModel, RefusesNonFiniteData) {
  auto obs = observe(accel_truth(), six_positions(), accel_sigma, nullptr);
  obs[2].measured(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(alignment::fit_sensor_model(obs).status, Status::non_finite);
  obs = observe(accel_truth(), six_positions(), accel_sigma, nullptr);
  obs[4].truth(0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(alignment::fit_sensor_model(obs).status, Status::non_finite);
}

TEST(SensorModel, RefusesSigmasThatAreNotPositive) {
  auto obs = observe(accel_truth(), six_positions(), accel_sigma, nullptr);
  obs[1].sigma = 0.0;
  EXPECT_EQ(alignment::fit_sensor_model(obs).status, Status::invalid_config);
  obs[1].sigma = -1e-5;
  EXPECT_EQ(alignment::fit_sensor_model(obs).status, Status::invalid_config);
}

TEST(SensorModel, CorrectionInvertsTheModel) {
  const SensorModel m = accel_truth();
  const alignment::SensorCorrection correction(m);
  ASSERT_TRUE(correction.valid());
  const Eigen::Vector3d truth(1.0, -4.0, 9.0);
  const Eigen::Vector3d measured = m.bias + (Eigen::Matrix3d::Identity() + m.k) * truth;
  // Values ~10 m/s^2 through a matrix of condition ~1: rounding ~1e-15.
  EXPECT_LT((correction(measured) - truth).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((alignment::correct(m, measured) - truth).cwiseAbs().maxCoeff(), 1e-13);

  SensorModel singular;
  singular.k = -Eigen::Matrix3d::Identity();
  EXPECT_FALSE(alignment::SensorCorrection(singular).valid());
}

}  // namespace
