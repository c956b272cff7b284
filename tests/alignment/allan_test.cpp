#include "alignment/allan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/units.hpp"

namespace {

using alignment::AllanAccumulator;
using alignment::AllanPoint;
using alignment::Status;

constexpr double tau0 = 0.005;           // 200 Hz [s]
constexpr std::size_t hour_of = 720000;  // samples in an hour at 200 Hz

// The rate noise of each axis: white (density `white`), a first-order Gauss-Markov process and
// a rate random walk (density `rrw`), plus a constant rate.
struct Noise {
  double white = 0.0;
  double gm_sigma = 0.0;
  double gm_tc = 1.0;
  double rrw = 0.0;
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
};

// Feeds `n` increments (the integral of the rate over each sample) to every accumulator. The
// coloured parts are integrated as the trapezoid of the sampled process plus the Brownian
// bridge's own part (variance q tau0^3 / 12 for a driving density q), exact for the random walk
// and for the Gauss-Markov process to O(tau0 / tc).
void simulate(const Noise& s, std::size_t n, std::uint64_t seed,
              std::initializer_list<AllanAccumulator*> into) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> w(0.0, 1.0);
  const double a = std::exp(-tau0 / s.gm_tc);
  const double gm_step = s.gm_sigma * std::sqrt(1.0 - a * a);
  const double gm_q = s.gm_sigma * std::sqrt(2.0 / s.gm_tc);  // driving density of the GM
  const double bridge = std::sqrt(tau0 * tau0 * tau0 / 12.0);
  Eigen::Vector3d gm;
  for (int i = 0; i < 3; ++i)
    gm(i) = s.gm_sigma * w(rng);  // stationary from the start
  Eigen::Vector3d walk = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    Eigen::Vector3d inc = s.rate * tau0;
    for (int i = 0; i < 3; ++i) {
      inc(i) += s.white * std::sqrt(tau0) * w(rng);
      if (s.gm_sigma > 0.0) {
        const double next = a * gm(i) + gm_step * w(rng);
        inc(i) += 0.5 * tau0 * (gm(i) + next) + gm_q * bridge * w(rng);
        gm(i) = next;
      }
      if (s.rrw > 0.0) {
        const double next = walk(i) + s.rrw * std::sqrt(tau0) * w(rng);
        inc(i) += 0.5 * tau0 * (walk(i) + next) + s.rrw * bridge * w(rng);
        walk(i) = next;
      }
    }
    for (AllanAccumulator* acc : into)
      acc->add(inc);
  }
}

double analytic_adev(const Noise& s, double tau) {
  double v = alignment::allan_variance_white(s.white, tau) +
             alignment::allan_variance_rate_random_walk(s.rrw, tau);
  if (s.gm_sigma > 0.0) v += alignment::allan_variance_gauss_markov(s.gm_sigma, s.gm_tc, tau);
  return std::sqrt(v);
}

// Every point within `n_sigma` of its own relative error of the analytic curve.
void expect_on_curve(const std::vector<AllanPoint>& points, const Noise& s, double n_sigma) {
  for (const AllanPoint& p : points) {
    const double truth = analytic_adev(s, p.tau_s);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(p.adev(i) / truth, 1.0, n_sigma * p.relative_error)
          << "tau " << p.tau_s << " axis " << i;
    }
  }
}

TEST(AllanDeviation, WhiteNoiseGivesTheRandomWalk) {
  // ARW 0.005 deg/sqrt(h) [rad/sqrt(s)], with the Earth rate and a g on z (a velocity sum's
  // size): the constant rates must not change the curve.
  Noise s;
  s.white = 0.005 * alignment::deg / 60.0;
  s.rate = Eigen::Vector3d(7.29e-5, 0.0, alignment::g0);
  AllanAccumulator acc(tau0);
  simulate(s, hour_of, 1, {&acc});
  EXPECT_EQ(acc.samples(), hour_of);
  EXPECT_EQ(acc.size(), hour_of);
  EXPECT_EQ(acc.merged(), 1u);
  const auto points = alignment::allan_deviation(acc);
  // m = 1 ... 65536: 720000 / 65536 = 10.99 clusters >= 9; 131072 gives 5.
  ASSERT_EQ(points.size(), 17u);
  EXPECT_DOUBLE_EQ(points.front().tau_s, tau0);
  EXPECT_EQ(points.back().m, 65536u);
  EXPECT_EQ(points.back().clusters, 10.0);
  // 4 x the nominal error: at m = 1 the overlapping estimate of white noise has 1.22 x the
  // nominal 1 / sqrt(2 (K - 1)) (adjacent second differences correlate by -1/2: the variance of
  // the mean square is 12 s^4 / N against 8 s^4 / N), at long tau less than it; 4 nominal is
  // at least 3.3 of the true sigmas for each of the 51 comparisons.
  expect_on_curve(points, s, 4.0);

  const auto terms = alignment::noise_terms(points);
  for (int i = 0; i < 3; ++i) {
    const alignment::NoiseTerm& n = terms[static_cast<std::size_t>(i)].random_walk;
    ASSERT_TRUE(n.found) << n.note;
    EXPECT_TRUE(n.note.empty());
    EXPECT_DOUBLE_EQ(n.tau_s, 1.0);
    // The best point has K = 720000 clusters: 0.083 % nominal; the weighted line is carried by
    // the first few points, whose errors correlate, so its error is about theirs: 4 nominal as
    // above.
    EXPECT_NEAR(n.relative_error, 1.0 / std::sqrt(2.0 * (hour_of - 1.0)), 1e-12);
    EXPECT_NEAR(n.value / s.white, 1.0, 4.0 * n.relative_error) << "axis " << i;
    // No rise: no rate random walk.
    EXPECT_FALSE(terms[static_cast<std::size_t>(i)].rate_random_walk.found);
  }
}

TEST(AllanDeviation, ConstantRatesDoNotChangeTheCurve) {
  // The same noise with and without a 1 g offset: the sums keep their digits (the first
  // increment is taken off each), so the curves agree to rounding, ~1e-12 here; 1e-9 is ample.
  Noise s;
  s.white = 2e-4;  // 20 ug/sqrt(Hz) [m/s^2/sqrt(Hz)]
  AllanAccumulator plain(tau0);
  simulate(s, hour_of / 10, 2, {&plain});
  s.rate = Eigen::Vector3d(alignment::g0, -alignment::g0, 1e3);
  AllanAccumulator offset(tau0);
  simulate(s, hour_of / 10, 2, {&offset});
  const auto a = alignment::allan_deviation(plain);
  const auto b = alignment::allan_deviation(offset);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t j = 0; j < a.size(); ++j) {
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(b[j].adev(i) / a[j].adev(i), 1.0, 1e-9) << "tau " << a[j].tau_s;
  }
}

TEST(AllanDeviation, GaussMarkovMatchesItsAnalyticCurve) {
  // sigma 1e-4, tc 2 s: the curve rises as a rate random walk below tc, peaks near 1.9 tc and
  // falls as white noise of density sigma sqrt(2 tc) beyond; all of it inside one hour.
  Noise s;
  s.gm_sigma = 1e-4;
  s.gm_tc = 2.0;
  AllanAccumulator acc(tau0);
  simulate(s, hour_of, 3, {&acc});
  // Within 4 nominal errors, as for white noise: the process is white beyond tc and a random
  // walk below it, whose overlapping estimates are no worse than the nominal.
  expect_on_curve(alignment::allan_deviation(acc), s, 4.0);
}

TEST(AllanDeviation, GaussMarkovCurveHasItsLimits) {
  // Below tc, a rate random walk of density sigma sqrt(2 / tc); beyond, white noise of density
  // sigma sqrt(2 tc); the series (x < 1) and the closed form meet at x = 1.
  const double sigma = 3e-5;
  const double tc = 50.0;
  const double k = sigma * std::sqrt(2.0 / tc);
  const double tau_small = 1e-3 * tc;
  // f(x) = (2/3) x^3 (1 - 3x/4 + ...): relative deviation 3x/4 = 7.5e-4 at x = 1e-3.
  EXPECT_NEAR(alignment::allan_variance_gauss_markov(sigma, tc, tau_small) /
                  alignment::allan_variance_rate_random_walk(k, tau_small),
              1.0, 1e-3);
  const double n = sigma * std::sqrt(2.0 * tc);
  const double tau_large = 1e4 * tc;
  // (2 x - 3) / (2 x): 1.5e-4 short at x = 1e4.
  EXPECT_NEAR(alignment::allan_variance_gauss_markov(sigma, tc, tau_large) /
                  alignment::allan_variance_white(n, tau_large),
              1.0, 2e-4);
  const double below = alignment::allan_variance_gauss_markov(sigma, tc, tc * (1.0 - 1e-12));
  const double above = alignment::allan_variance_gauss_markov(sigma, tc, tc * (1.0 + 1e-12));
  EXPECT_NEAR(below / above, 1.0, 1e-10);
  // Even at x = 1e-6 the series keeps the x^3 law that the closed form loses to cancellation.
  EXPECT_NEAR(alignment::allan_variance_gauss_markov(sigma, tc, 1e-6 * tc) /
                  alignment::allan_variance_rate_random_walk(k, 1e-6 * tc),
              1.0, 1e-5);
}

// White + Gauss-Markov + rate random walk, the simulator's noise: a flat minimum near 80 s.
Noise floor_noise() {
  Noise s;
  s.white = 1e-4;
  s.gm_sigma = 3e-5;
  s.gm_tc = 5.0;
  s.rrw = 3e-6;
  return s;
}

TEST(AllanDeviation, BiasInstabilityIsTheFlatMinimum) {
  const Noise s = floor_noise();
  AllanAccumulator acc(tau0);
  simulate(s, hour_of, 4, {&acc});
  const auto points = alignment::allan_deviation(acc);
  expect_on_curve(points, s, 4.0);
  // The analytic curve's minimum, on a fine grid (0.1 % steps in tau).
  double lowest = std::numeric_limits<double>::infinity();
  for (double tau = 1.0; tau < 1000.0; tau *= 1.001)
    lowest = std::min(lowest, analytic_adev(s, tau));
  const auto terms = alignment::noise_terms(points);
  for (int i = 0; i < 3; ++i) {
    const alignment::NoiseTerms& t = terms[static_cast<std::size_t>(i)];
    ASSERT_TRUE(t.bias_instability.found) << t.bias_instability.note;
    // The minimum lies near 80 s, on ~44 clusters (11 % nominal); octave sampling of a floor
    // this flat misses its bottom by < 3 %. 30 % is the bound, ~2.5 sigma.
    EXPECT_NEAR(t.bias_instability.value / (lowest / 0.664), 1.0, 0.3) << "axis " << i;
    EXPECT_GT(t.bias_instability.tau_s, 20.0);
    EXPECT_LT(t.bias_instability.tau_s, 330.0);
    // The random walk is still read off the short-tau points: the GM adds < 0.1 % there.
    ASSERT_TRUE(t.random_walk.found);
    EXPECT_NEAR(t.random_walk.value / s.white, 1.0, 4.0 * t.random_walk.relative_error);
  }
}

TEST(AllanDeviation, RateRandomWalkIsTheRisingLine) {
  // White 1e-5 and a rate random walk 1e-4: they cross at sqrt(3) N / K = 0.17 s, and the +1/2
  // line holds from ~0.6 s to the end of the hour.
  Noise s;
  s.white = 1e-5;
  s.rrw = 1e-4;
  AllanAccumulator acc(tau0);
  simulate(s, hour_of, 5, {&acc});
  const auto points = alignment::allan_deviation(acc);
  expect_on_curve(points, s, 4.0);
  const auto terms = alignment::noise_terms(points);
  for (int i = 0; i < 3; ++i) {
    const alignment::NoiseTerm& k = terms[static_cast<std::size_t>(i)].rate_random_walk;
    ASSERT_TRUE(k.found) << k.note;
    EXPECT_DOUBLE_EQ(k.tau_s, 3.0);
    // The best point used has ~5600 clusters (0.94 % nominal). Over 30 seeds (90 axes) the
    // estimate spread 1.27 %, 1.35 x that nominal (a random walk's second differences correlate
    // beyond one cluster), with a mean of +0.3 %: 4 nominal is 3 of the true sigmas.
    EXPECT_LT(k.relative_error, 0.02);
    EXPECT_NEAR(k.value / s.rrw, 1.0, 4.0 * k.relative_error) << "axis " << i;
    const alignment::NoiseTerm& n = terms[static_cast<std::size_t>(i)].random_walk;
    ASSERT_TRUE(n.found);
    // The random walk lifts the last points of the -1/2 line: over the same 30 seeds N read
    // +0.64 % high with a spread of 0.07 %; 2 % bounds it.
    EXPECT_NEAR(n.value / s.white, 1.0, 0.02);
  }
}

TEST(AllanDeviation, MergedPairsGiveTheSameLongTauCurve) {
  Noise s = floor_noise();
  AllanAccumulator full(tau0);
  AllanAccumulator capped(tau0, 1024);
  simulate(s, hour_of, 6, {&full, &capped});
  // 720000 samples halve 10 times into 703 increments of 1024 samples (128 left pending).
  EXPECT_EQ(capped.merged(), 1024u);
  EXPECT_EQ(capped.size(), 703u);
  EXPECT_EQ(capped.samples(), hour_of);
  EXPECT_DOUBLE_EQ(capped.base_interval_s(), 1024 * tau0);
  const auto a = alignment::allan_deviation(full);
  const auto b = alignment::allan_deviation(capped);
  ASSERT_GE(b.size(), 5u);  // 5.12 s ... 81.92 s (703 / 64 = 10 clusters)
  for (const AllanPoint& p : b) {
    const auto same =
        std::find_if(a.begin(), a.end(), [&](const AllanPoint& q) { return q.m == p.m; });
    ASSERT_NE(same, a.end()) << p.m;
    EXPECT_DOUBLE_EQ(same->tau_s, p.tau_s);
    // The same data with fewer overlaps: the two estimates differ by less than the coarser
    // one's own error; 3 of them.
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(p.adev(i) / same->adev(i), 1.0, 3.0 * p.relative_error) << "tau " << p.tau_s;
  }
}

TEST(AllanDeviation, RefusesAndCountsNonFiniteIncrements) {
  AllanAccumulator acc(tau0);
  EXPECT_EQ(acc.add(Eigen::Vector3d(1e-6, 2e-6, 3e-6)), Status::ok);
  EXPECT_EQ(acc.add(Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0)),
            Status::non_finite);
  EXPECT_EQ(acc.add(Eigen::Vector3d(0.0, std::numeric_limits<double>::infinity(), 0.0)),
            Status::non_finite);
  EXPECT_EQ(acc.add(Eigen::Vector3d(2e-6, 1e-6, 0.0)), Status::ok);
  EXPECT_EQ(acc.samples(), 2u);
  EXPECT_EQ(acc.rejected(), 2u);
  EXPECT_EQ(acc.size(), 2u);
  for (const Eigen::Vector3d& theta : acc.sums())
    EXPECT_TRUE(theta.allFinite());
}

TEST(AllanDeviation, FlagsARecordTooShort) {
  AllanAccumulator acc(tau0);
  for (int k = 0; k < 8; ++k)
    acc.add(Eigen::Vector3d::Constant(1e-6 * (k % 3)));
  // 8 increments: not even 9 clusters of one sample.
  EXPECT_TRUE(alignment::allan_deviation(acc).empty());
  EXPECT_EQ(alignment::check_cluster_time(acc, tau0), Status::too_short);
  const auto terms = alignment::noise_terms(alignment::allan_deviation(acc));
  for (const alignment::NoiseTerms& t : terms) {
    EXPECT_FALSE(t.random_walk.found);
    EXPECT_FALSE(t.bias_instability.found);
    EXPECT_FALSE(t.rate_random_walk.found);
    EXPECT_FALSE(t.bias_instability.note.empty());
  }

  // 20 s of white noise: the curve still falls at its longest cluster time (2.2 s).
  Noise s;
  s.white = 1e-4;
  AllanAccumulator white(tau0);
  simulate(s, 4000, 7, {&white});
  const auto points = alignment::allan_deviation(white);
  ASSERT_FALSE(points.empty());
  for (const alignment::NoiseTerms& t : alignment::noise_terms(points)) {
    EXPECT_TRUE(t.random_walk.found);
    EXPECT_FALSE(t.bias_instability.found);
    EXPECT_NE(t.bias_instability.note.find("record too short"), std::string::npos)
        << t.bias_instability.note;
  }
}

TEST(AllanDeviation, ChecksARequestedClusterTime) {
  AllanAccumulator acc(tau0);
  for (std::size_t k = 0; k < 9000; ++k)
    acc.add(Eigen::Vector3d::Zero());
  // 45 s of record: nine clusters of 5 s, not of 5.01 s.
  EXPECT_EQ(alignment::check_cluster_time(acc, 5.0), Status::ok);
  EXPECT_EQ(alignment::check_cluster_time(acc, 5.01), Status::too_short);
  EXPECT_EQ(alignment::check_cluster_time(acc, 0.5 * tau0), Status::invalid_config);
  EXPECT_EQ(alignment::check_cluster_time(acc, 0.0), Status::invalid_config);
  EXPECT_EQ(alignment::check_cluster_time(AllanAccumulator(0.0), 1.0), Status::invalid_config);
}

}  // namespace
