// The same campaign at two paces of the virtual clock gives the same results and recordings, bit
// for bit: the IMU's own counter is every alignment's time base, and the simulation goes through
// the same states whatever the pace.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/procedures/campaign_fixture.hpp"

namespace {

using namespace campaign_test;
using procedures::TrialRecord;

TEST(CampaignRun, ResultsDoNotDependOnTheTimeScale) {
  TempDir dir;
  const fs::path campaign = source("tests/procedures/campaigns/series.yaml");
  const std::int64_t fast = run_in_process(campaign, dir.path() / "fast");
  // Paced at 20,000 simulated seconds per second: at least 0.4 s of real time for its ~3 h.
  const std::int64_t paced = run_in_process(campaign, dir.path() / "paced", 20000.0);
  procedures::Store a(dir.path() / "fast" / "bench.sqlite");
  procedures::Store b(dir.path() / "paced" / "bench.sqlite");
  const std::vector<TrialRecord> ta = a.trials(fast);
  const std::vector<TrialRecord> tb = b.trials(paced);
  ASSERT_EQ(ta.size(), 4U);
  ASSERT_EQ(tb.size(), ta.size());
  // The pace was kept: the bench time at 20,000 s per real second.
  EXPECT_GE(b.campaign(paced)->wall_duration_s, b.campaign(paced)->bench_duration_s / 20000.0);
  for (std::size_t i = 0; i < ta.size(); ++i) {
    ASSERT_EQ(ta[i].alignments.size(), 1U);
    // Bit for bit: the IMU's own counter is the time base, and the virtual clock runs the
    // simulation through the same states whatever the pace.
    EXPECT_EQ(ta[i].alignments[0].heading_deg, tb[i].alignments[0].heading_deg) << i;
    EXPECT_EQ(ta[i].power_on_temp_c, tb[i].power_on_temp_c) << i;
    EXPECT_EQ(read_text(dir.path() / "fast" / "recordings" / ta[i].recording),
              read_text(dir.path() / "paced" / "recordings" / tb[i].recording))
        << ta[i].recording;
  }
}

}  // namespace
