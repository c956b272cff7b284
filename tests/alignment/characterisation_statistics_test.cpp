// The noise terms of a 4-hour static record of the simulated IMU, read by
// reports::static_record_figures, against the simulator's own noise model. Labelled "slow": each
// record (2.88 million samples) took 1.6 s to simulate and 0.9 s to reduce in a release build
// (measured on the 2 shared cores; 5 s for the suite's two records), so the sanitizer run
// leaves it out.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/allan.hpp"
#include "alignment/attitude.hpp"
#include "alignment/earth.hpp"
#include "reports/characterisation.hpp"
#include "tests/alignment/simulated_recording.hpp"

namespace {

using devices::sim::ImuErrorModel;
using devices::sim::ImuModel;

const alignment::Site site{bench_test::paper_latitude, 300.0};
constexpr double rate_hz = 200.0;
constexpr double ambient_c = 20.0;
constexpr double record_s = 4.0 * alignment::hour;

/// The analytic Allan deviation of the simulator's noise: white + first-order Gauss-Markov +
/// rate random walk, the three processes it sums (devices/sim/imu_model.cpp).
double model_adev(double white, double gm_sigma, double gm_tau_s, double rrw, double tau) {
  return std::sqrt(alignment::allan_variance_white(white, tau) +
                   alignment::allan_variance_gauss_markov(gm_sigma, gm_tau_s, tau) +
                   alignment::allan_variance_rate_random_walk(rrw, tau));
}

/// Where the analytic curve has its first minimum: tau [s] and sigma_min.
struct Floor {
  double tau_s;
  double adev;
};
Floor first_minimum(double white, double gm_sigma, double gm_tau_s, double rrw) {
  // Scanned at 1/64 octave from 10 ms, far finer than the minimum's flatness.
  const double step = std::exp2(1.0 / 64.0);
  double tau = 0.01;
  double adev = model_adev(white, gm_sigma, gm_tau_s, rrw, tau);
  for (; tau < 1e7; tau *= step) {
    const double next = model_adev(white, gm_sigma, gm_tau_s, rrw, tau * step);
    if (next > adev) break;
    adev = next;
  }
  return {tau, adev};
}

/// The bias instability the simulator truly has, as an Allan reading can find it: the first
/// minimum of its analytic Allan deviation over 0.664 (sqrt(2 ln 2 / pi)). The simulator's
/// instability is a Gauss-Markov process, not IEEE Std 952's flicker noise, so its
/// `instability_sigma` is not the figure B: B is defined by the flat floor of a curve,
/// sigma_min = 0.664 B, and the floor of the simulator's curve is this minimum. The first one:
/// without a rate random walk (the accelerometers) the Gauss-Markov hump is followed by a fall
/// towards zero at infinite tau, which no record reaches and no data sheet calls a floor.
double true_bias_instability(const Floor& floor) {
  return floor.adev / std::sqrt(2.0 * std::log(2.0) / alignment::pi);
}

/// The figures of a 4-hour warm static record of the simulated IMU with `model`.
reports::StaticRecordFigures simulate_figures(const ImuErrorModel& model, std::uint64_t seed) {
  // Warm: powered and advanced 2 h first, so that the warm-up (500 s) and the self-heating
  // (600 s) are gone (e^-12) and the chamber holds the air constant: what is left is the noise.
  ImuModel imu(model, site, rate_hz, seed, ambient_c);
  imu.set_power(true);
  imu.advance(2.0 * alignment::hour, ambient_c);
  const alignment::Euler attitude{30.0 * alignment::deg, 0.0, 0.0};
  const auto samples = bench_test::record_at_rest(imu, attitude, record_s, ambient_c);
  const Eigen::Matrix3d c_nb = alignment::dcm_from_euler(attitude).transpose();
  reports::StaticRecordOptions options;
  options.cluster_times_s = {1.0, 100.0, 1000.0};
  options.specific_force_b = c_nb * alignment::static_specific_force_n(site);
  options.rate_b = c_nb * alignment::earth_rate_n(site);
  return reports::static_record_figures(samples, rate_hz, options);
}

/// The default model with a 40 times larger gyro rate random walk (0.02 deg/h/sqrt(h)): its
/// curve's floor moves from ~22000 s to ~300 s, inside a 4-hour record.
ImuErrorModel rising_gyro_model() {
  ImuErrorModel m;
  m.gyro_rate_random_walk *= 40.0;
  return m;
}

class CharacterisationStatistics : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    figures = new reports::StaticRecordFigures(simulate_figures(model, 7));
    rising = new reports::StaticRecordFigures(simulate_figures(rising_model, 8));
  }
  static void TearDownTestSuite() {
    delete figures;
    delete rising;
    figures = rising = nullptr;
  }

  static inline const ImuErrorModel model{};
  static inline const ImuErrorModel rising_model = rising_gyro_model();
  static inline reports::StaticRecordFigures* figures = nullptr;  // of `model`
  static inline reports::StaticRecordFigures* rising = nullptr;   // of `rising_model`
};

// ARW and VRW are read on the -1/2 line, whose best point (tau = 5 ms, 2.9e6 clusters) has a
// relative error of 0.04 %, and the line at tau = 1 s about 0.6 % (14400 clusters): 10 % is
// over 15 sigma from noise, and yet catches a factor error (a sqrt(2) or a wrong interval).
TEST_F(CharacterisationStatistics, RandomWalksWithinTenPercent) {
  ASSERT_EQ(figures->samples, static_cast<std::size_t>(record_s * rate_hz));
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    const alignment::NoiseTerm& arw = figures->gyro_terms[a].random_walk;
    const alignment::NoiseTerm& vrw = figures->accel_terms[a].random_walk;
    ASSERT_TRUE(arw.found) << arw.note;
    ASSERT_TRUE(vrw.found) << vrw.note;
    EXPECT_NEAR(arw.value / model.angle_random_walk, 1.0, 0.10);
    EXPECT_NEAR(vrw.value / model.velocity_random_walk, 1.0, 0.10);
    EXPECT_LT(arw.relative_error, 0.01);
  }
}

// The minimum of the curve: the octave points about the floor (tau 164, 328, 655 s) have 87, 43
// and 21 clusters, 8 to 16 % each, and the minimum of noisy points is biased low; 30 % covers
// that, a factor error (the 0.664 left out is 50 %) does not pass. The default accelerometers'
// floor is at ~220 s (measured: 1.31 to 1.53 micro-g against the truth's 1.50).
TEST_F(CharacterisationStatistics, AccelBiasInstabilityWithinThirtyPercentOfTheCurvesFloor) {
  const Floor floor = first_minimum(model.velocity_random_walk, model.accel_instability_sigma,
                                    model.accel_instability_tau_s, 0.0);
  const double truth = true_bias_instability(floor);
  EXPECT_NEAR(floor.tau_s, 250.0, 100.0);
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    const alignment::NoiseTerm& accel = figures->accel_terms[a].bias_instability;
    ASSERT_TRUE(accel.found) << accel.note;
    EXPECT_NEAR(accel.value / truth, 1.0, 0.30)
        << accel.value / (1e-6 * alignment::g0) << " micro-g at " << accel.tau_s << " s";
  }
}

// The default gyros' floor is at ~22000 s (its white noise and Gauss-Markov drift fall until the
// rate random walk takes over): a 4-hour record's longest octave point is 1311 s (ten clusters),
// so the curve still falls there and the bias instability must be flagged not found, not read
// off the last point. The same record with a 40 times larger rate random walk has its floor at
// ~300 s, and there the gyro figure is read within 30 % like the accelerometers' (measured:
// 0.0074 to 0.0079 deg/h against the truth's 0.0075).
TEST_F(CharacterisationStatistics, GyroBiasInstabilityFlaggedBeyondTheRecordAndFoundWithin) {
  const Floor far = first_minimum(model.angle_random_walk, model.gyro_instability_sigma,
                                  model.gyro_instability_tau_s, model.gyro_rate_random_walk);
  EXPECT_GT(far.tau_s, 15000.0);
  const Floor near =
      first_minimum(rising_model.angle_random_walk, rising_model.gyro_instability_sigma,
                    rising_model.gyro_instability_tau_s, rising_model.gyro_rate_random_walk);
  EXPECT_NEAR(near.tau_s, 300.0, 100.0);
  const double truth = true_bias_instability(near);
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    const alignment::NoiseTerm& flagged = figures->gyro_terms[a].bias_instability;
    EXPECT_FALSE(flagged.found);
    EXPECT_NE(flagged.note.find("still falls"), std::string::npos) << flagged.note;
    const alignment::NoiseTerm& gyro = rising->gyro_terms[a].bias_instability;
    ASSERT_TRUE(gyro.found) << gyro.note;
    EXPECT_NEAR(gyro.value / truth, 1.0, 0.30)
        << gyro.value / (alignment::deg / alignment::hour) << " deg/h at " << gyro.tau_s << " s";
  }
}

// The record resolves the cluster times asked for, has no holes, and has its in-run means.
TEST_F(CharacterisationStatistics, AFourHourRecordResolvesItsClusterTimes) {
  EXPECT_EQ(figures->rejected, 0u);
  EXPECT_NEAR(figures->hours, 4.0, 1e-9);
  EXPECT_EQ(figures->in_run_means, 144u);
  for (const std::string& w : figures->warnings) {
    EXPECT_EQ(w.find("not resolvable"), std::string::npos) << w;
    EXPECT_EQ(w.find("irregular"), std::string::npos) << w;
  }
}

// The simulated accelerometers have no acceleration random walk, yet the rise of their
// Gauss-Markov hump (655 to 1311 s) can pass for one on some axes: any that is read there comes
// with its warning; the default gyros, whose curve still falls, read none.
TEST_F(CharacterisationStatistics, ARateRandomWalkFromFewClustersIsFlagged) {
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    EXPECT_FALSE(figures->gyro_terms[a].rate_random_walk.found);
    const alignment::NoiseTerm& accel = figures->accel_terms[a].rate_random_walk;
    if (!accel.found) continue;
    std::string flag = "accel x: acceleration random walk read only from";
    flag[6] = static_cast<char>('x' + a);
    EXPECT_TRUE(std::any_of(figures->warnings.begin(), figures->warnings.end(),
                            [&](const std::string& w) { return w.find(flag) == 0; }));
  }
}

}  // namespace
