// The shipped calibrations, run on the simulated bench, against the simulator's own truth: the
// fitted eq. 15 and eq. 16 cubics must take the warm-up drift of a cold start out to the level
// the paper reports (about 1e-5 g over the 5-minute alignment), at every chamber temperature
// the slope calibration visited. The bench only ever saw the IMU's CAN frames.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "alignment/compensation.hpp"
#include "alignment/units.hpp"
#include "tests/procedures/campaign_fixture.hpp"
#include "tests/procedures/simulated_truth.hpp"

namespace {

using namespace campaign_test;
using procedures::CoefficientKind;

TEST(Calibration, CompensatedWarmUpDriftOverFiveMinutesIsAtMostAbout1e5g) {
  TempDir dir;
  run_in_process(source("configs/campaigns/temperature-calibration.yaml"), dir.path());
  run_in_process(source("configs/campaigns/slope-calibration.yaml"), dir.path());
  procedures::Store store(dir.path() / "bench.sqlite");
  const alignment::AccelCompensation compensation = procedures::to_compensation(
      store.latest_coefficients("SIM-0001", CoefficientKind::temperature),
      store.latest_coefficients("SIM-0001", CoefficientKind::slope));
  ASSERT_TRUE(compensation.temperature && compensation.slope);

  const devices::config::BenchConfig bench = sim_bench();
  const alignment::Site site{bench.latitude_rad, bench.height_m};
  for (const double ambient : {0.0, 20.0, 40.0}) {
    const BiasHistory h = cold_start_bias(ambient, 300.0, site);
    const double t0 = h.temp_c.front();
    const Eigen::Vector3d raw = h.bias.back() - h.bias.front();
    const Eigen::Vector3d residual_end =
        h.bias.back() - alignment::predicted_bias(compensation, h.temp_c.back(), t0);
    const Eigen::Vector3d residual_start =
        h.bias.front() - alignment::predicted_bias(compensation, t0, t0);
    const Eigen::Vector3d drift = residual_end - residual_start;
    std::printf(
        "[          ] cold start at %4.0f C: drift over 300 s raw [%+.1f %+.1f %+.1f] ug, "
        "compensated [%+.2f %+.2f %+.2f] ug\n",
        ambient, raw.x() / alignment::g0 * 1e6, raw.y() / alignment::g0 * 1e6,
        raw.z() / alignment::g0 * 1e6, drift.x() / alignment::g0 * 1e6,
        drift.y() / alignment::g0 * 1e6, drift.z() / alignment::g0 * 1e6);
    for (Eigen::Index axis = 0; axis < 3; ++axis) {
      // The paper's figure: the compensated output drifts by about 1e-5 g in 5 min. The raw
      // warm-up is 1e-4 to 2e-4 g there, so this asks the fits for a tenth of it or better.
      EXPECT_LE(std::abs(drift(axis)), 1e-5 * alignment::g0)
          << "axis " << axis << " at " << ambient << " C";
      EXPECT_GT(std::abs(raw(axis)), 5.0 * std::abs(drift(axis)));
    }
  }
}

}  // namespace
