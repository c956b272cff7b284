#pragma once

#include <cstdint>
#include <random>

namespace devices::sim {

/// One stream of standard normal draws of the simulated IMU: std::mt19937_64 with
/// std::normal_distribution<double>(0, 1) over it, which every recorded result of the project
/// comes from. The distribution keeps the second value of each pair it draws, so a stream owns
/// its own.
class NormalStream {
 public:
  explicit NormalStream(std::uint64_t seed) : rng_(seed) {}

  /// The next draw.
  double operator()() { return normal_(rng_); }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace devices::sim
