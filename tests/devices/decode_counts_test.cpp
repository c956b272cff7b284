#include "devices/decode_counts.hpp"

#include <gtest/gtest.h>

namespace {

// The one loss fraction: the decoder's counts and a trial's window (samples it kept against
// samples lost on the bus or in the source's queue) are judged by the same rule.
TEST(LossFraction, IsLostOverSentAndZeroWhenNothingWasSent) {
  EXPECT_EQ(devices::loss_fraction(0, 0), 0.0);
  EXPECT_EQ(devices::loss_fraction(99, 1), 1.0 / 100.0);
  EXPECT_EQ(devices::loss_fraction(0, 5), 1.0);
  EXPECT_EQ(devices::loss_fraction(12000, 0), 0.0);
}

TEST(LossFraction, DecodeCountsUseTheSameRule) {
  devices::DecodeCounts c;
  c.samples = 11988;
  c.lost_samples = 12;
  c.crc_errors = 3;  // refused samples are counted lost too, not again here
  EXPECT_EQ(c.loss_fraction(), devices::loss_fraction(11988, 12));
  EXPECT_EQ(c.loss_fraction(), 0.001);
}

}  // namespace
