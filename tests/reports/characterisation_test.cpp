// reports::static_record_figures on short synthetic records: white noise of known densities on
// known biases, with the defects each warning is for.
#include "reports/characterisation.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "alignment/units.hpp"
#include "devices/can/imu_log.hpp"
#include "procedures/runner.hpp"

namespace {

using alignment::ImuSample;
using testing::HasSubstr;

constexpr double rate_hz = 100.0;
constexpr double dt = 1.0 / rate_hz;
constexpr double arw = 0.002 * alignment::deg / 60.0;  // 0.002 deg/sqrt(h) [rad/sqrt(s)]
constexpr double vrw = 20e-6 * alignment::g0;          // 20 micro-g/sqrt(Hz) [m/s/sqrt(s)]
const Eigen::Vector3d rate_b{1e-5, 4e-5, 6e-5};        // the Earth rate, some attitude [rad/s]
const Eigen::Vector3d force_b{0.1, -0.2, 9.79};        // gravity likewise [m/s^2]
const Eigen::Vector3d gyro_bias{1e-7, -2e-7, 3e-7};    // [rad/s]
const Eigen::Vector3d accel_bias{2e-4, -1e-4, 3e-4};   // [m/s^2]

/// `duration_s` of white noise on the biases; `warmup(t)` adds to the accelerometer bias.
template <typename Warmup>
std::vector<ImuSample> record(double duration_s, std::uint64_t seed, Warmup warmup) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal;
  std::vector<ImuSample> samples(static_cast<std::size_t>(std::llround(duration_s * rate_hz)));
  for (std::size_t k = 0; k < samples.size(); ++k) {
    ImuSample& s = samples[k];
    s.t_s = static_cast<double>(k + 1) * dt;
    for (int a = 0; a < 3; ++a) {
      s.dtheta(a) = (rate_b(a) + gyro_bias(a)) * dt + arw * std::sqrt(dt) * normal(engine);
      s.dv(a) = (force_b(a) + accel_bias(a) + warmup(s.t_s)(a)) * dt +
                vrw * std::sqrt(dt) * normal(engine);
    }
  }
  return samples;
}

std::vector<ImuSample> record(double duration_s, std::uint64_t seed = 1) {
  return record(duration_s, seed, [](double) { return Eigen::Vector3d::Zero().eval(); });
}

reports::StaticRecordOptions options() {
  reports::StaticRecordOptions o;
  o.rate_b = rate_b;
  o.specific_force_b = force_b;
  return o;
}

bool warned(const reports::StaticRecordFigures& f, const std::string& text) {
  for (const std::string& w : f.warnings) {
    if (w.find(text) != std::string::npos) return true;
  }
  return false;
}

// Ten minutes of white noise: the random walks are there, but the curve still falls at its
// longest cluster time, so neither bias instability nor rate random walk can be read, and the
// warnings say so for every axis of both triads.
TEST(StaticRecordFigures, TenMinutesFlagBiasInstabilityAndRateRandomWalkNotFound) {
  const auto f = reports::static_record_figures(record(600.0), rate_hz, options());
  EXPECT_EQ(f.samples, 60000u);
  EXPECT_EQ(f.rejected, 0u);
  ASSERT_FALSE(f.gyro_adev.empty());
  for (std::size_t a = 0; a < 3; ++a) {
    SCOPED_TRACE(a);
    const std::string axis = std::string(1, static_cast<char>('x' + a));
    ASSERT_TRUE(f.gyro_terms[a].random_walk.found);
    ASSERT_TRUE(f.accel_terms[a].random_walk.found);
    // The best point (tau 10 ms, 60000 clusters) is good to 0.3 %, the line to ~1 %: 5 %.
    EXPECT_NEAR(f.gyro_terms[a].random_walk.value / arw, 1.0, 0.05);
    EXPECT_NEAR(f.accel_terms[a].random_walk.value / vrw, 1.0, 0.05);
    EXPECT_FALSE(f.gyro_terms[a].bias_instability.found);
    EXPECT_FALSE(f.accel_terms[a].bias_instability.found);
    EXPECT_FALSE(f.gyro_terms[a].rate_random_walk.found);
    EXPECT_TRUE(warned(f, "gyro " + axis + ": bias instability not found: "));
    EXPECT_TRUE(warned(f, "gyro " + axis + ": rate random walk not found: "));
    EXPECT_TRUE(warned(f, "accel " + axis + ": bias instability not found: "));
    // The biases: the mean's 1-sigma is the density over sqrt(600 s); 5 sigma.
    EXPECT_NEAR(f.gyro_bias(a), gyro_bias(a), 5.0 * arw / std::sqrt(600.0));
    EXPECT_NEAR(f.accel_bias(a), accel_bias(a), 5.0 * vrw / std::sqrt(600.0));
    // Six 100 s means of white noise spread by N / sqrt(100 s); five degrees of freedom give
    // the sample sigma a 1-sigma of ~32 %, so only a factor is caught.
    EXPECT_GT(f.gyro_in_run_sigma(a), 0.3 * arw / 10.0);
    EXPECT_LT(f.gyro_in_run_sigma(a), 2.0 * arw / 10.0);
  }
  EXPECT_EQ(f.in_run_means, 6u);
  EXPECT_FALSE(f.warmup.has_value());
  EXPECT_FALSE(warned(f, "irregular"));
}

TEST(StaticRecordFigures, WarnsOfAClusterTimeTheRecordCannotResolve) {
  auto o = options();
  o.cluster_times_s = {10.0, 3600.0};
  const auto f = reports::static_record_figures(record(600.0), rate_hz, o);
  EXPECT_FALSE(warned(f, "cluster time 10 s"));
  EXPECT_TRUE(warned(f, "cluster time 3600 s not resolvable"))
      << testing::PrintToString(f.warnings);
  EXPECT_TRUE(warned(f, "9.00 h needed"));
}

TEST(StaticRecordFigures, LeavesOutNonFiniteSamplesAndWarnsOfLostOnes) {
  auto samples = record(300.0);
  samples[100].dv.x() = std::nan("");
  samples[200].dtheta.z() = std::numeric_limits<double>::infinity();
  samples.erase(samples.begin() + 1000, samples.begin() + 1003);  // three samples lost
  const auto f = reports::static_record_figures(samples, rate_hz, options());
  EXPECT_EQ(f.rejected, 2u);
  EXPECT_EQ(f.samples, 30000u - 5u);
  EXPECT_TRUE(warned(f, "2 samples with a NaN or an infinity left out"));
  // The two left-out samples are steps of 2 intervals too: 3 irregular steps, 5 samples lost.
  EXPECT_TRUE(warned(f, "3 irregular sample steps (the first at t = 1.020 s), 5 samples lost"))
      << testing::PrintToString(f.warnings);
}

TEST(StaticRecordFigures, WarnsOfARecordTooShortForTwoMeans) {
  const auto f = reports::static_record_figures(record(150.0), rate_hz, options());
  EXPECT_EQ(f.in_run_means, 1u);
  EXPECT_EQ(f.gyro_in_run_sigma, Eigen::Vector3d::Zero());
  EXPECT_TRUE(warned(f, "too short for two 100 s means"));
}

TEST(StaticRecordFigures, AnEmptyRecordGivesOnlyWarnings) {
  const auto f = reports::static_record_figures({}, rate_hz, options());
  EXPECT_EQ(f.samples, 0u);
  EXPECT_TRUE(f.gyro_adev.empty());
  EXPECT_TRUE(warned(f, "no usable samples"));
  EXPECT_TRUE(warned(reports::static_record_figures({}, 0.0, options()), "not a rate"));
}

// An exponential warm-up A e^-t/tau of the accelerometers leaves the band at tau ln(A / band),
// found within the 10 s of the means; one that is still outside the band in the last quarter of
// the record (tau 900 s: 109 micro-g above that quarter's mean at its start) is flagged.
TEST(StaticRecordFigures, WarmupTimeOfAColdRecord) {
  // The 10 s means scatter by 20 / sqrt(10) = 6.3 micro-g: a band of 50 is 8 of them.
  constexpr double amplitude = 2000e-6 * alignment::g0;
  constexpr double band = 50e-6 * alignment::g0;
  auto o = options();
  o.warmup_band_mps2 = band;
  const auto warming = [&](double tau_s) {
    return [=](double t) { return Eigen::Vector3d(amplitude * std::exp(-t / tau_s), 0.0, 0.0); };
  };
  const auto quick = reports::static_record_figures(record(900.0, 2, warming(60.0)), rate_hz, o);
  ASSERT_TRUE(quick.warmup.has_value());
  EXPECT_TRUE(quick.warmup->settled);
  EXPECT_NEAR(quick.warmup->time_s, 60.0 * std::log(amplitude / band), 10.0);
  EXPECT_FALSE(warned(quick, "warm-up"));

  const auto slow = reports::static_record_figures(record(900.0, 3, warming(900.0)), rate_hz, o);
  ASSERT_TRUE(slow.warmup.has_value());
  EXPECT_FALSE(slow.warmup->settled);
  EXPECT_TRUE(warned(slow, "warm-up not settled")) << testing::PrintToString(slow.warnings);
}

// The report reads a static record's log sample by sample (hours to days of it are never held
// in memory): its figures are those of the same samples in memory, computed here the way they
// were before the record was streamed (the Allan sums of every sample, two-pass statistics of
// the means kept in a vector), within the rounding of the running sums.
TEST(StaticRecordReports, StreamedFiguresAreThoseOfTheRecordInMemory) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(testing::TempDir()) / ("static_stream_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "recordings");
  const devices::ImuFraming framing;
  procedures::ImuSetup imu;
  imu.rate_hz = rate_hz;
  imu.framing = framing;
  // 400 s of a cold start: white noise and a warm-up of 1000 micro-g that settles in a minute.
  const auto warming = [](double t) {
    return Eigen::Vector3d(1000e-6 * alignment::g0 * std::exp(-t / 20.0), 0.0, 0.0);
  };
  const fs::path file = procedures::recording_file(dir, 1, "static", 0, 1);
  devices::can::write_imu_log(file, record(400.0, 4, warming), framing, rate_hz);

  procedures::StepRecord step;
  step.name = "static";
  step.kind = "static-record";
  step.total_trials = step.done_trials = 1;
  step.start = procedures::Start::cold;
  const alignment::Site site{45.0 * alignment::deg, 0.0};
  std::vector<std::string> missing;
  const auto reports = reports::static_record_reports({step}, 1, dir, imu, site, nullptr, missing);
  ASSERT_EQ(reports.size(), 1U);
  const reports::StaticRecordFigures& streamed = reports[0].figures;
  const reports::StaticRecordOptions& o = reports[0].options;
  ASSERT_TRUE(o.warmup_band_mps2.has_value());

  // In memory: the samples as the log gives them back (quantised by the IMU's frames).
  const std::vector<ImuSample> samples = devices::can::read_imu_log(file, framing, rate_hz).samples;
  fs::remove_all(dir);
  ASSERT_EQ(streamed.samples, samples.size());
  ASSERT_EQ(samples.size(), 40000U);
  alignment::AllanAccumulator gyro(dt);
  alignment::AllanAccumulator accel(dt);
  Eigen::Vector3d sum_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dv = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> gyro_means, accel_means, warmup_means;
  std::vector<double> warmup_centres;
  Eigen::Vector3d block_dtheta = Eigen::Vector3d::Zero(), block_dv = Eigen::Vector3d::Zero(),
                  warmup_dv = Eigen::Vector3d::Zero();
  const auto in_run_block = static_cast<std::size_t>(std::llround(o.averaging_s * rate_hz));
  const auto warmup_block = static_cast<std::size_t>(std::llround(10.0 * rate_hz));
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const ImuSample& s = samples[k];
    gyro.add(s.dtheta);
    accel.add(s.dv);
    sum_dtheta += s.dtheta;
    sum_dv += s.dv;
    block_dtheta += s.dtheta;
    block_dv += s.dv;
    warmup_dv += s.dv;
    if ((k + 1) % in_run_block == 0) {
      gyro_means.push_back(block_dtheta / (static_cast<double>(in_run_block) * dt));
      accel_means.push_back(block_dv / (static_cast<double>(in_run_block) * dt));
      block_dtheta.setZero();
      block_dv.setZero();
    }
    if ((k + 1) % warmup_block == 0) {
      warmup_means.push_back(warmup_dv / (static_cast<double>(warmup_block) * dt));
      warmup_centres.push_back(s.t_s - 0.5 * static_cast<double>(warmup_block) * dt);
      warmup_dv.setZero();
    }
  }
  const auto sigma = [](const std::vector<Eigen::Vector3d>& means) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& m : means)
      mean += m;
    mean /= static_cast<double>(means.size());
    Eigen::Vector3d squares = Eigen::Vector3d::Zero();
    for (const auto& m : means)
      squares += (m - mean).cwiseAbs2();
    return (squares / static_cast<double>(means.size() - 1)).cwiseSqrt().eval();
  };
  // Relative rounding of sums of 40,000 samples (or of 4 means) about other origins: below
  // 1e-12; a figure that differed by a sample or a mean would differ by 1e-5 or more.
  constexpr double rounding = 1e-9;
  const auto expect_close = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(a(i), b(i), rounding * std::max(std::abs(b(i)), 1e-30)) << i;
  };
  const auto gyro_adev = alignment::allan_deviation(gyro);
  const auto accel_adev = alignment::allan_deviation(accel);
  ASSERT_EQ(streamed.gyro_adev.size(), gyro_adev.size());
  ASSERT_EQ(streamed.accel_adev.size(), accel_adev.size());
  for (std::size_t i = 0; i < gyro_adev.size(); ++i) {
    EXPECT_EQ(streamed.gyro_adev[i].tau_s, gyro_adev[i].tau_s);
    expect_close(streamed.gyro_adev[i].adev, gyro_adev[i].adev);
    expect_close(streamed.accel_adev[i].adev, accel_adev[i].adev);
  }
  const double n = static_cast<double>(samples.size());
  expect_close(streamed.gyro_bias, sum_dtheta / n / dt - o.rate_b);
  expect_close(streamed.accel_bias, sum_dv / n / dt - o.specific_force_b);
  ASSERT_EQ(streamed.in_run_means, gyro_means.size());
  expect_close(streamed.gyro_in_run_sigma, sigma(gyro_means));
  expect_close(streamed.accel_in_run_sigma, sigma(accel_means));
  const alignment::WarmupTime warmup =
      alignment::warmup_time(warmup_centres, warmup_means, *o.warmup_band_mps2, 0.25 * n * dt);
  ASSERT_TRUE(streamed.warmup.has_value());
  ASSERT_EQ(warmup.status, alignment::Status::ok);
  EXPECT_EQ(streamed.warmup->time_s, warmup.time_s);
  EXPECT_EQ(streamed.warmup->settled, warmup.settled);
  // And the in-memory entry point gives the streamed figures to the last bit.
  const auto in_memory = reports::static_record_figures(samples, rate_hz, o);
  EXPECT_EQ(in_memory.warnings, streamed.warnings);
  EXPECT_EQ(in_memory.gyro_in_run_sigma, streamed.gyro_in_run_sigma);
}

}  // namespace
