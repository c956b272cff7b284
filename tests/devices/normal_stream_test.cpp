// The simulated IMU's random streams (devices/sim/normal_stream.hpp) draw what std::mt19937_64
// and libstdc++'s std::normal_distribution drew before them, bit for bit: every seed's recorded
// results depend on it.
#include "devices/sim/normal_stream.hpp"

#include <cstdint>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

namespace {

// The seeds of the IMU model's three streams for seed 1 (imu_model.cpp), and the edges.
constexpr std::uint64_t seeds[] = {1, 1 ^ 0x6e6f697365ULL, 1 ^ 0x6472696674ULL, 0, 5489, ~0ULL};

TEST(MersenneTwister64, GivesTheNumbersOfStdMt19937x64ForEverySeed) {
  for (const std::uint64_t seed : seeds) {
    std::mt19937_64 reference(seed);
    devices::sim::MersenneTwister64 engine(seed);
    // A million numbers: 3,205 twists of the state, each part of the recurrence many times.
    for (int i = 0; i < 1'000'000; ++i)
      ASSERT_EQ(engine(), reference()) << "seed " << seed << ", number " << i;
  }
  // The one the standard gives ([rand.predef]): the 10,000th of a default-seeded engine.
  devices::sim::MersenneTwister64 engine(5489);
  for (int i = 1; i < 10'000; ++i)
    engine();
  EXPECT_EQ(engine(), 9981545732273789042ULL);
}

TEST(NormalStream, DrawsWhatLibstdcxxNormalDistributionDrewBitForBit) {
#ifndef __GLIBCXX__
  GTEST_SKIP() << "the reference is libstdc++'s std::normal_distribution";
#endif
  for (const std::uint64_t seed : seeds) {
    std::mt19937_64 engine(seed);
    std::normal_distribution<double> reference(0.0, 1.0);
    devices::sim::NormalStream normal(seed);
    for (int i = 0; i < 1'000'000; ++i) {
      const double want = reference(engine);
      const double got = normal();
      ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0)
          << "seed " << seed << ", draw " << i << ": " << got << " instead of " << want;
    }
  }
}

}  // namespace
