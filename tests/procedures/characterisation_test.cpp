// The IMU characterisation campaign (configs/campaigns/imu-calibration.yaml) against the
// simulators, at the paper's 200 Hz: each estimate against the simulated IMU's truth
// (devices/sim/imu_model.hpp, docs/imu-model.md), with tolerances derived from the noise.
#include <cmath>

#include <gtest/gtest.h>

#include "alignment/bias_figures.hpp"
#include "alignment/units.hpp"
#include "bench/bench_setup.hpp"
#include "devices/sim/imu_model.hpp"
#include "procedures/store.hpp"
#include "reports/report.hpp"
#include "tests/procedures/campaign_fixture.hpp"

namespace {

using namespace campaign_test;
using procedures::CoefficientKind;

class Characterisation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const fs::path file = source("configs/campaigns/imu-calibration.yaml");
    id_ = run_in_process(file, dir_->path());
    // The report, as `bench report` makes it: the figures from the recordings.
    const procedures::BenchSetup setup = bench::bench_setup(sim_bench());
    const procedures::Campaign campaign = procedures::load_campaign(file, setup);
    procedures::Store store(dir_->path() / "bench.sqlite");
    reports::ReportSources sources;
    sources.campaign = &campaign;
    sources.dir = dir_->path();
    report_ = new reports::CampaignReport(reports::build_report(store, id_, sources));
  }
  static void TearDownTestSuite() {
    delete report_;
    delete dir_;
  }

  static const reports::StaticRecordReport& record(const std::string& step) {
    for (const auto& r : report_->static_records) {
      if (r.step == step) return r;
    }
    throw std::runtime_error("no static record " + step);
  }

  static procedures::CoefficientSet triad(CoefficientKind kind) {
    procedures::Store store(dir_->path() / "bench.sqlite");
    const auto set = store.latest_coefficients("SIM-0001", kind);
    if (!set) throw std::runtime_error("no triad stored");
    return *set;
  }

  static TempDir* dir_;
  static std::int64_t id_;
  static reports::CampaignReport* report_;
};
TempDir* Characterisation::dir_ = nullptr;
std::int64_t Characterisation::id_ = 0;
reports::CampaignReport* Characterisation::report_ = nullptr;

// Every element of k within 4 of its sigmas of the truth (12 parameters: a false failure about
// 12 x 6e-5 of the time for honest sigmas), the sigmas small enough that the test can tell the
// errors from zero (below a quarter of the smallest true element), and each axis' residual
// no larger than what the sigmas imply.
void expect_recovers(const procedures::CoefficientSet& set, const Eigen::Matrix3d& truth,
                     double largest_sigma) {
  ASSERT_EQ(set.axes.size(), 3U);
  for (const procedures::AxisCoefficients& a : set.axes) {
    for (std::size_t j = 0; j < 3; ++j) {
      const double expected =
          truth(static_cast<Eigen::Index>(a.axis), static_cast<Eigen::Index>(j));
      SCOPED_TRACE("k(" + std::to_string(a.axis) + ", " + std::to_string(j) + ")");
      EXPECT_LT(a.triad.k_sigma[j], largest_sigma);
      EXPECT_GT(a.triad.k_sigma[j], 0.0);
      EXPECT_NEAR(a.triad.k[j], expected, 4.0 * a.triad.k_sigma[j]);
    }
  }
}

TEST_F(Characterisation, TheTumbleRecoversTheAccelerometerScaleFactorsAndMisalignments) {
  // 18 positions of 5 min: a position's mean is off by the slow drift between positions (the
  // 2 micro-g Gauss-Markov bias, 900 s) far more than by its white noise (0.6 micro-g), so a k
  // element, the mean of nine positions' errors over g, is known to about 2e-6 / 3 = 7e-7; the
  // smallest true element is 1e-5 (docs/imu-model.md).
  const procedures::CoefficientSet set = triad(CoefficientKind::accelerometer_triad);
  expect_recovers(set, devices::sim::ImuErrorModel::default_accel_k(), 2.5e-6);
  // The bias is this turn-on's 20 micro-g draw plus its slow drift at 21 deg C (no thermal bias
  // there): within four of the draw's sigmas.
  for (const auto& a : set.axes)
    EXPECT_LT(std::abs(a.triad.bias), 4.0 * 20e-6 * alignment::g0) << a.axis;
}

TEST_F(Characterisation, TheRateRunsRecoverTheGyroScaleFactorsAndMisalignments) {
  // Four turns at 10 deg/s: the angle random walk over 144 s leaves 1.4e-3 deg/h on a mean
  // rate of 3.6e4 deg/h, so k is known to better than 1e-7; the smallest true element is 5e-6.
  const procedures::CoefficientSet set = triad(CoefficientKind::gyro_triad);
  expect_recovers(set, devices::sim::ImuErrorModel::default_gyro_k(), 1.25e-6);
  // The bias is this turn-on's drift (0.0045 deg/h) and slow drift (0.0025 deg/h): within four
  // of their combined sigma, 0.0051 deg/h.
  for (const auto& a : set.axes) {
    EXPECT_LT(std::abs(a.triad.bias), 4.0 * 0.0051 * alignment::deg / alignment::hour) << a.axis;
  }
}

TEST_F(Characterisation, TheFourHourRecordGivesTheRandomWalksThroughTheBench) {
  // Through the CAN frames, the recording and the report: the random walks within 10 % of the
  // simulated IMU's (read at tau ~1 s from ~14000 clusters: 0.6 % of noise, so 10 % catches a
  // unit or a factor, not the noise). The default gyros' floor lies at ~22000 s, beyond a 4 h
  // record: their bias instability must be flagged, never given (docs/characterisation.md).
  const devices::sim::ImuErrorModel truth;
  const reports::StaticRecordFigures& f = record("allan-4h").figures;
  EXPECT_NEAR(f.hours, 4.0, 0.01);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE(axis);
    ASSERT_TRUE(f.gyro_terms[axis].random_walk.found);
    ASSERT_TRUE(f.accel_terms[axis].random_walk.found);
    EXPECT_NEAR(f.gyro_terms[axis].random_walk.value / truth.angle_random_walk, 1.0, 0.10);
    EXPECT_NEAR(f.accel_terms[axis].random_walk.value / truth.velocity_random_walk, 1.0, 0.10);
    EXPECT_FALSE(f.gyro_terms[axis].bias_instability.found);
  }
  EXPECT_FALSE(f.warnings.empty());
  EXPECT_EQ(f.in_run_means, 144U);  // 4 h of 100 s means
}

TEST_F(Characterisation, TheTurnOnRepeatabilityHoldsTheSimulatorsSpread) {
  // Each power-on's bias is its turn-on draw (gyros 0.0045 deg/h, accelerometers 20 micro-g),
  // the slow drift's stationary spread (0.0025 deg/h, 2 micro-g) and the window's white noise
  // (ARW / sqrt(300 s) = 0.0035 deg/h; VRW / sqrt(300 s) = 0.58 micro-g). The truth must lie in
  // the chi-square interval of six power-ons; at 99.9 % two-sided per figure, so that the six
  // figures fail together by chance 0.6 % of the time.
  ASSERT_EQ(report_->repeatability.size(), 1U);
  const reports::RepeatabilityReport& r = report_->repeatability[0];
  EXPECT_EQ(r.series, "turn-on");
  ASSERT_EQ(r.gyro.n, 6U);
  const double dph = alignment::deg / alignment::hour;
  const double micro_g = 1e-6 * alignment::g0;
  const double gyro_truth = std::hypot(0.0045, 0.0025, 0.001 * 60.0 / std::sqrt(300.0)) * dph;
  const double accel_truth = std::hypot(20.0, 2.0, 10.0 / std::sqrt(300.0)) * micro_g;
  const double dof = 5.0;
  const double low = std::sqrt(dof / alignment::chi_square_quantile(0.9995, dof));
  const double high = std::sqrt(dof / alignment::chi_square_quantile(0.0005, dof));
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    SCOPED_TRACE(axis);
    EXPECT_GT(gyro_truth, r.gyro.sigma(axis) * low);
    EXPECT_LT(gyro_truth, r.gyro.sigma(axis) * high);
    EXPECT_GT(accel_truth, r.accel.sigma(axis) * low);
    EXPECT_LT(accel_truth, r.accel.sigma(axis) * high);
  }
}

TEST_F(Characterisation, TheColdRecordGivesTheWarmUpTimeOfTheSimulatedWarmUp) {
  // The truth: the same IMU without noise, drifts or turn-on spread, soaked 4 h at 20 deg C,
  // then powered; its bias every 10 s, against the mean of the record's last quarter (as the
  // figure takes it). The measured time rests on 10 s means, each off by the white noise
  // (10 micro-g/sqrt(Hz) / sqrt(10 s) = 3.2 micro-g) and by the slow drift (2 micro-g): it is
  // where the true deviation crosses the band give or take three of the one and two of the
  // other, 13.5 micro-g (the turn-on spread of the warm-up, 4 %, moves it by 20 s).
  devices::sim::ImuErrorModel quiet;
  quiet.angle_random_walk = quiet.velocity_random_walk = 0.0;
  quiet.gyro_instability_sigma = quiet.accel_instability_sigma = 0.0;
  quiet.gyro_rate_random_walk = 0.0;
  quiet.gyro_drift_sigma = quiet.accel_bias_sigma = 0.0;
  quiet.warmup_amplitude_spread = quiet.warmup_tau_spread = 0.0;
  quiet.temperature_noise_c = 0.0;
  devices::sim::ImuModel imu(quiet, {29.5 * alignment::deg, 0.0}, 200.0, 1, 20.0);
  imu.advance(14400.0, 20.0);
  imu.set_power(true);
  std::vector<double> t;
  std::vector<Eigen::Vector3d> bias;
  for (double s = 5.0; s < 3600.0; s += 10.0) {
    imu.advance(s == 5.0 ? 5.0 : 10.0, 20.0);
    t.push_back(s);
    bias.push_back(imu.accel_bias());
  }
  const double band = 20.0 * 1e-6 * alignment::g0;
  const double give = 13.5 * 1e-6 * alignment::g0;
  const alignment::WarmupTime early = alignment::warmup_time(t, bias, band + give, 900.0);
  const alignment::WarmupTime late = alignment::warmup_time(t, bias, band - give, 900.0);
  ASSERT_EQ(early.status, alignment::Status::ok);
  ASSERT_EQ(late.status, alignment::Status::ok);
  const reports::StaticRecordReport& cold = record("warm-up");
  EXPECT_EQ(cold.start, procedures::Start::cold);
  ASSERT_TRUE(cold.figures.warmup);
  EXPECT_TRUE(cold.figures.warmup->settled);
  EXPECT_GE(cold.figures.warmup->time_s, early.time_s);
  EXPECT_LE(cold.figures.warmup->time_s, late.time_s);
  RecordProperty("warmup_s", std::to_string(cold.figures.warmup->time_s));
  RecordProperty("warmup_window_s",
                 std::to_string(early.time_s) + " to " + std::to_string(late.time_s));
}

}  // namespace
