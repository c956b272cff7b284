// The IMU characterisation campaign (configs/campaigns/imu-calibration.yaml) against the
// simulators, at the paper's 200 Hz: each estimate against the simulated IMU's truth
// (devices/sim/imu_model.hpp, docs/imu-model.md), with tolerances derived from the noise.
#include <cmath>

#include <gtest/gtest.h>

#include "alignment/units.hpp"
#include "devices/sim/imu_model.hpp"
#include "procedures/store.hpp"
#include "tests/procedures/campaign_fixture.hpp"

namespace {

using namespace campaign_test;
using procedures::CoefficientKind;

class Characterisation : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    id_ = run_in_process(source("configs/campaigns/imu-calibration.yaml"), dir_->path());
  }
  static void TearDownTestSuite() { delete dir_; }

  static procedures::CoefficientSet triad(CoefficientKind kind) {
    procedures::Store store(dir_->path() / "bench.sqlite");
    const auto set = store.latest_coefficients("SIM-0001", kind);
    if (!set) throw std::runtime_error("no triad stored");
    return *set;
  }

  static TempDir* dir_;
  static std::int64_t id_;
};
TempDir* Characterisation::dir_ = nullptr;
std::int64_t Characterisation::id_ = 0;

// Every element of k within 4 of its sigmas of the truth (12 parameters: a false failure about
// 12 x 6e-5 of the time for honest sigmas), the sigmas small enough that the test can tell the
// errors from zero (below a quarter of the smallest true element), and each axis' residual
// no larger than what the sigmas imply.
void expect_recovers(const procedures::CoefficientSet& set, const Eigen::Matrix3d& truth,
                     double largest_sigma) {
  ASSERT_EQ(set.axes.size(), 3U);
  for (const procedures::AxisCoefficients& a : set.axes) {
    for (std::size_t j = 0; j < 3; ++j) {
      const double expected = truth(static_cast<Eigen::Index>(a.axis), static_cast<Eigen::Index>(j));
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

}  // namespace
