#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

/// The random draws of the simulated IMU: bit for bit those of std::mt19937_64 and of
/// std::normal_distribution<double>(0, 1) over it as libstdc++ computes them, which every
/// recorded result of the project so far came from, in 14 ns a normal draw instead of 23. A
/// sample draws sixteen (alignment_benchmark's imu_model_samples: 473 ns a sample before, 251
/// after, with the per-sample drift coefficients computed once).
namespace devices::sim {

/// The 64-bit Mersenne Twister, std::mt19937_64 to the bit (the standard fixes its every output:
/// the 10,000th of seed 5489 is 9981545732273789042), with the twist free of branches: libstdc++
/// picks the twist matrix with a branch on each word's low bit, which is mispredicted half the
/// time: 9.4 ns a number there, 2.4 here.
class MersenneTwister64 {
 public:
  explicit MersenneTwister64(std::uint64_t seed) {
    x_[0] = seed;
    for (std::size_t i = 1; i < n; ++i)
      x_[i] = 6364136223846793005ULL * (x_[i - 1] ^ (x_[i - 1] >> 62)) + i;
  }

  /// The next number, uniform over all 64-bit values.
  std::uint64_t operator()() {
    if (next_ == n) twist();
    std::uint64_t z = x_[next_++];
    z ^= (z >> 29) & 0x5555555555555555ULL;
    z ^= (z << 17) & 0x71d67fffeda60000ULL;
    z ^= (z << 37) & 0xfff7eee000000000ULL;
    return z ^ (z >> 43);
  }

 private:
  static constexpr std::size_t n = 312;  // words of state
  static constexpr std::size_t m = 156;  // the shift of the recurrence
  static constexpr std::uint64_t upper = ~std::uint64_t{0} << 31;

  // One word of the recurrence from x[k], x[k + 1] and x[k + m] (indices mod n).
  static std::uint64_t next_word(std::uint64_t x_k, std::uint64_t x_k1, std::uint64_t x_km) {
    const std::uint64_t y = (x_k & upper) | (x_k1 & ~upper);
    return x_km ^ (y >> 1) ^ ((std::uint64_t{0} - (y & 1)) & 0xb5026f5aa96619e9ULL);
  }

  void twist() {
    for (std::size_t k = 0; k < n - m; ++k)
      x_[k] = next_word(x_[k], x_[k + 1], x_[k + m]);
    for (std::size_t k = n - m; k < n - 1; ++k)
      x_[k] = next_word(x_[k], x_[k + 1], x_[k + m - n]);
    x_[n - 1] = next_word(x_[n - 1], x_[0], x_[m - 1]);
    next_ = 0;
  }

  std::array<std::uint64_t, n> x_{};
  std::size_t next_ = n;  // the next word to temper; n: all used, twist first
};

/// Standard normal draws from a MersenneTwister64: those of libstdc++'s
/// std::normal_distribution<double>{0, 1} over std::mt19937_64, bit for bit. That is
/// Marsaglia's polar method: two uniform draws in (-1, 1) until they fall inside the unit
/// circle, a pair of normals from each such point, the second kept for the next draw. A uniform
/// draw is libstdc++'s generate_canonical<double, 53>: one 64-bit number over 2^64, rounded to
/// the nearest double, and just below 1 where that rounds to 1.
class NormalStream {
 public:
  explicit NormalStream(std::uint64_t seed) : engine_(seed) {}

  /// The next draw of N(0, 1).
  double operator()() {
    // libstdc++ scales each draw by the standard deviation 1 and adds the mean 0: the product is
    // exact, and the sum too, but for a draw of -0.0 (a point on the unit circle), which it
    // turns into +0.0.
    if (saved_available_) {
      saved_available_ = false;
      return saved_ + 0.0;
    }
    double x = 0.0;
    double y = 0.0;
    double r2 = 0.0;
    do {
      x = 2.0 * uniform() - 1.0;
      y = 2.0 * uniform() - 1.0;
      r2 = x * x + y * y;
    } while (r2 > 1.0 || r2 == 0.0);
    const double mult = std::sqrt(-2 * std::log(r2) / r2);
    saved_ = x * mult;
    saved_available_ = true;
    return y * mult + 0.0;
  }

 private:
  // The number in two exact halves, so that their sum rounds once, as the conversion of the
  // whole number does, and without the branch on the top bit that the compiler emits for it.
  double uniform() {
    const std::uint64_t v = engine_();
    const double u = (static_cast<double>(static_cast<std::int64_t>(v >> 32)) * 0x1p32 +
                      static_cast<double>(static_cast<std::int64_t>(v & 0xffffffffU))) *
                     0x1p-64;
    return u >= 1.0 ? std::nextafter(1.0, 0.0) : u;
  }

  MersenneTwister64 engine_;
  double saved_ = 0.0;
  bool saved_available_ = false;
};

}  // namespace devices::sim
