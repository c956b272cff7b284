#include "alignment/bias_figures.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/units.hpp"

namespace {

using alignment::Status;

TEST(BiasFigures, ChiSquareQuantilesMatchTheTables) {
  struct Row {
    double p;
    double dof;
    double x;  // the tables' value, to their digits
    double tol;
  };
  // Abramowitz & Stegun table 26.8 / NIST handbook 1.3.6.7.4, to the digits given there.
  const Row rows[] = {
      {0.025, 5.0, 0.8312, 5e-5},   {0.975, 5.0, 12.833, 5e-4},    {0.025, 1.0, 9.821e-4, 5e-8},
      {0.975, 1.0, 5.0239, 5e-5},   {0.05, 10.0, 3.9403, 5e-5},    {0.95, 10.0, 18.307, 5e-4},
      {0.025, 100.0, 74.222, 5e-4}, {0.975, 100.0, 129.561, 5e-4}, {0.5, 4.0, 3.3567, 5e-5},
  };
  for (const Row& r : rows)
    EXPECT_NEAR(alignment::chi_square_quantile(r.p, r.dof), r.x, r.tol) << r.p << ", " << r.dof;
  // Two degrees of freedom have the closed form -2 ln(1 - p): the quantile to ~1e-15.
  for (double p : {1e-6, 0.025, 0.5, 0.975, 0.999999}) {
    const double exact = -2.0 * std::log1p(-p);
    EXPECT_NEAR(alignment::chi_square_quantile(p, 2.0), exact, 1e-13 * exact) << p;
  }
  EXPECT_TRUE(std::isnan(alignment::chi_square_quantile(0.0, 3.0)));
  EXPECT_TRUE(std::isnan(alignment::chi_square_quantile(1.0, 3.0)));
  EXPECT_TRUE(std::isnan(alignment::chi_square_quantile(0.5, 0.0)));
}

TEST(BiasFigures, RepeatabilityIsTheSampleSpreadWithItsInterval) {
  std::vector<Eigen::Vector3d> biases;
  for (double b : {1.0, 2.0, 3.0, 4.0, 5.0})
    biases.emplace_back(b, 10.0 * b, -b);
  const alignment::Repeatability r = alignment::turn_on_repeatability(biases);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_EQ(r.n, 5u);
  EXPECT_NEAR(r.mean(0), 3.0, 1e-15);
  EXPECT_NEAR(r.mean(2), -3.0, 1e-15);
  // s = sqrt(10 / 4); 4 dof: chi2(0.975) = 11.1433, chi2(0.025) = 0.484419.
  const double s = std::sqrt(2.5);
  EXPECT_NEAR(r.sigma(0), s, 1e-15);
  EXPECT_NEAR(r.sigma(1), 10.0 * s, 1e-14);
  EXPECT_NEAR(r.sigma_low(0), s * std::sqrt(4.0 / 11.1433), 1e-5);
  EXPECT_NEAR(r.sigma_high(0), s * std::sqrt(4.0 / 0.484419), 1e-5);
  EXPECT_NEAR(r.sigma_high(1) / r.sigma_high(0), 10.0, 1e-12);
}

TEST(BiasFigures, RepeatabilityIntervalCoversAtItsConfidence) {
  // 4000 series of 10 power-ons: the 95 % interval holds the true sigma in a fraction
  // 0.95 +- sqrt(0.95 x 0.05 / 4000) = 0.0034 of them per axis; 0.015 is 4.4 of those.
  std::mt19937_64 rng(11);
  const double truth = 3e-6 * alignment::g0;  // 3 ug
  std::normal_distribution<double> bias(50e-6 * alignment::g0, truth);
  constexpr int series = 4000;
  Eigen::Vector3d covered = Eigen::Vector3d::Zero();
  for (int k = 0; k < series; ++k) {
    std::vector<Eigen::Vector3d> b(10);
    for (Eigen::Vector3d& v : b)
      v << bias(rng), bias(rng), bias(rng);
    const alignment::Repeatability r = alignment::turn_on_repeatability(b);
    ASSERT_EQ(r.status, Status::ok);
    for (int i = 0; i < 3; ++i) {
      if (r.sigma_low(i) <= truth && truth <= r.sigma_high(i)) covered(i) += 1.0;
    }
  }
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(covered(i) / series, 0.95, 0.015) << "axis " << i;
}

TEST(BiasFigures, RepeatabilityRefusesBadInput) {
  const std::vector<Eigen::Vector3d> one{Eigen::Vector3d::Ones()};
  EXPECT_EQ(alignment::turn_on_repeatability(one).status, Status::too_few_distinct);
  EXPECT_EQ(alignment::turn_on_repeatability({}).status, Status::too_few_distinct);
  std::vector<Eigen::Vector3d> nan{Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero()};
  nan[1](2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(alignment::turn_on_repeatability(nan).status, Status::non_finite);
  const std::vector<Eigen::Vector3d> two{Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero()};
  EXPECT_EQ(alignment::turn_on_repeatability(two, 1.0).status, Status::invalid_config);
  EXPECT_EQ(alignment::turn_on_repeatability(two, 0.0).status, Status::invalid_config);
  EXPECT_EQ(alignment::turn_on_repeatability(two, 0.9).status, Status::ok);
}

// A warm-up A_i exp(-t / tau_i) on each axis plus the noise of 10 s means, sampled every
// 10 s at the centre of each mean's window, for `duration` seconds.
struct Warmup {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> bias;
};

constexpr double band = 1e-5 * alignment::g0;  // 10 ug
const Eigen::Vector3d amplitude = Eigen::Vector3d(50.0, -30.0, 20.0) * band;
const Eigen::Vector3d time_constant(300.0, 200.0, 400.0);
const Eigen::Vector3d level = Eigen::Vector3d(30e-6, -20e-6, 5e-6) * alignment::g0;
constexpr double noise = band / 100.0;

Warmup warmup(double duration, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> w(0.0, noise);
  Warmup r;
  for (double t = 5.0; t < duration; t += 10.0) {
    r.t.push_back(t);
    Eigen::Vector3d b = level;
    for (int i = 0; i < 3; ++i)
      b(i) += amplitude(i) * std::exp(-t / time_constant(i)) + w(rng);
    r.bias.push_back(b);
  }
  return r;
}

TEST(BiasFigures, WarmupTimeIsWhereTheBiasEntersTheBand) {
  // Axis i enters the band at tau_i ln(|A_i| / band): 1174, 680 and 1198 s; the last decides.
  const double expected = 400.0 * std::log(20.0);
  const Warmup w = warmup(4.0 * alignment::hour, 21);
  const alignment::WarmupTime r = alignment::warmup_time(w.t, w.bias, band, 1800.0);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_TRUE(r.settled);
  // The first point inside the band follows the crossing within one 10 s step. The noise
  // (band / 100) moves the crossing by noise / slope = tau / 100 = 4 s per sigma: 10 s + 4 sigma
  // of it is 26 s; the final level (180 means) is off by band / 1300, which moves it < 1 s.
  EXPECT_GT(r.time_s, expected - 16.0);
  EXPECT_LT(r.time_s, expected + 26.0);
  // The final level: the mean of 180 noisy means, noise / sqrt(180); the tail is e^-27 A.
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(r.final_level(i), level(i), 4.0 * noise / std::sqrt(180.0)) << i;
}

TEST(BiasFigures, WarmupFlagsARecordTooShortToSettle) {
  // 1300 s with a final window of 600 s: the window's mean is still 2.1 bands above the level
  // on x (1.8 on z), and x stays more than a band above that until ~830 s, inside the window.
  const Warmup w = warmup(1300.0, 22);
  const alignment::WarmupTime r = alignment::warmup_time(w.t, w.bias, band, 600.0);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_FALSE(r.settled);
  EXPECT_GT(r.time_s, 700.0);

  // A settled record whose y bias steps by 3 bands 100 s before its end: the final 300 s mean
  // is 1/3 of the way up, so the step's first point is 2 bands off it, inside the window.
  Warmup step = warmup(4.0 * alignment::hour, 23);
  for (std::size_t k = 0; k < step.t.size(); ++k) {
    if (step.t[k] > step.t.back() - 100.0) step.bias[k](1) += 3.0 * band;
  }
  const alignment::WarmupTime s = alignment::warmup_time(step.t, step.bias, band, 300.0);
  ASSERT_EQ(s.status, Status::ok);
  EXPECT_FALSE(s.settled);
  EXPECT_LE(s.time_s, step.t.back());
}

TEST(BiasFigures, WarmupOfASettledRecordIsItsStart) {
  std::vector<double> t{0.0, 10.0, 20.0, 30.0};
  std::vector<Eigen::Vector3d> b(4, Eigen::Vector3d(1e-4, 2e-4, 3e-4));
  const alignment::WarmupTime r = alignment::warmup_time(t, b, 1e-6, 10.0);
  ASSERT_EQ(r.status, Status::ok);
  EXPECT_TRUE(r.settled);
  EXPECT_EQ(r.time_s, 0.0);
}

TEST(BiasFigures, WarmupRefusesBadInput) {
  std::vector<double> t{0.0, 10.0, 20.0};
  std::vector<Eigen::Vector3d> b(3, Eigen::Vector3d::Zero());
  EXPECT_EQ(alignment::warmup_time({}, {}, 1.0, 1.0).status, Status::empty_input);
  EXPECT_EQ(alignment::warmup_time(t, std::span(b).first(2), 1.0, 1.0).status, Status::empty_input);
  EXPECT_EQ(alignment::warmup_time(t, b, 0.0, 1.0).status, Status::invalid_config);
  EXPECT_EQ(alignment::warmup_time(t, b, 1.0, -1.0).status, Status::invalid_config);
  std::vector<double> back{0.0, 10.0, 10.0};
  EXPECT_EQ(alignment::warmup_time(back, b, 1.0, 1.0).status, Status::irregular_interval);
  b[1](0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(alignment::warmup_time(t, b, 1.0, 1.0).status, Status::non_finite);
}

}  // namespace
