#include "alignment/allan.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "alignment/units.hpp"

namespace alignment {

AllanAccumulator::AllanAccumulator(double interval_s, std::size_t cap)
    : interval_s_(std::isfinite(interval_s) && interval_s > 0.0 ? interval_s : 0.0),
      cap_(std::max<std::size_t>(16, cap + cap % 2)) {}

Status AllanAccumulator::add(const Eigen::Vector3d& increment) {
  if (!increment.allFinite()) {
    ++rejected_;
    return Status::non_finite;
  }
  // A constant rate (the Earth rate, gravity) is a line in the sums, which the second
  // differences cancel; taking the first increment off every one keeps the sums near zero, so
  // that hours of g x t do not eat the digits of the noise.
  if (samples_ == 0) trend_ = increment;
  ++samples_;
  pending_ += increment - trend_;
  if (++pending_count_ < factor_) return Status::ok;
  sums_.push_back(sums_.back() + pending_);
  pending_.setZero();
  pending_count_ = 0;
  if (sums_.size() > cap_) {
    // cap_ increments (cap_ + 1 sums, cap_ even): keep theta_0, theta_2, ..., theta_cap, the
    // sums of pairs of increments at twice the base interval.
    for (std::size_t i = 1; 2 * i < sums_.size(); ++i)
      sums_[i] = sums_[2 * i];
    sums_.resize(cap_ / 2 + 1);
    factor_ *= 2;
  }
  return Status::ok;
}

std::vector<AllanPoint> allan_deviation(const AllanAccumulator& accumulator) {
  std::vector<AllanPoint> points;
  if (!accumulator.valid()) return points;
  const std::vector<Eigen::Vector3d>& theta = accumulator.sums();
  const std::size_t n = accumulator.size();
  const double tau0 = accumulator.base_interval_s();
  for (std::size_t m = 1; n / m >= min_allan_clusters; m *= 2) {
    // Overlapping estimator (IEEE 952 annex C, on the angle sums): with N + 1 sums there are
    // N + 1 - 2m second differences.
    const std::size_t terms = n + 1 - 2 * m;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < terms; ++k) {
      const Eigen::Vector3d d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
      sum += d.cwiseAbs2();
    }
    const double tau = static_cast<double>(m) * tau0;
    AllanPoint p;
    p.tau_s = tau;
    p.m = m * accumulator.merged();
    p.adev = (sum / (2.0 * tau * tau * static_cast<double>(terms))).cwiseSqrt();
    p.clusters = std::floor(static_cast<double>(n) / static_cast<double>(m));
    // The non-overlapping estimate's error (IEEE 952 annex C); the overlapping estimator's is
    // smaller, so this is conservative.
    p.relative_error = 1.0 / std::sqrt(2.0 * (p.clusters - 1.0));
    points.push_back(p);
  }
  return points;
}

Status check_cluster_time(const AllanAccumulator& accumulator, double tau_s) {
  if (!accumulator.valid() || !std::isfinite(tau_s) || !(tau_s > 0.0)) {
    return Status::invalid_config;
  }
  // A cluster time below the resolution cannot be formed; 1e-9 absorbs the rounding of a tau
  // that is a multiple of the interval.
  const double base = accumulator.base_interval_s();
  if (tau_s < base * (1.0 - 1e-9)) return Status::invalid_config;
  const double duration = static_cast<double>(accumulator.size()) * base;
  if (duration < static_cast<double>(min_allan_clusters) * tau_s * (1.0 - 1e-9)) {
    return Status::too_short;
  }
  return Status::ok;
}

namespace {

// Local log-log slope between points i and i + 1 of one axis.
double slope(const std::vector<AllanPoint>& p, std::size_t i, Eigen::Index axis) {
  return std::log(p[i + 1].adev(axis) / p[i].adev(axis)) / std::log(p[i + 1].tau_s / p[i].tau_s);
}

// How far a local slope may stray from a noise term's -1/2 or +1/2 and still be read as it.
constexpr double slope_band = 0.15;

// The line of slope `power` through the points in [first, last] read at tau = `at`:
// exp(weighted mean of log(adev) + power log(at / tau)). Each point weighs 2 (K - 1), the
// inverse of its relative variance, so the many-cluster points carry the estimate rather than
// the long-tau ones, whose 10-25 % errors would otherwise dominate a plain mean.
NoiseTerm read_line(const std::vector<AllanPoint>& p, const std::vector<std::size_t>& used,
                    Eigen::Index axis, double power, double at) {
  NoiseTerm t;
  double sum = 0.0;
  double weights = 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i : used) {
    const double w = 2.0 * (p[i].clusters - 1.0);
    sum += w * (std::log(p[i].adev(axis)) + power * std::log(at / p[i].tau_s));
    weights += w;
    best = std::min(best, p[i].relative_error);
  }
  t.found = true;
  t.value = std::exp(sum / weights);
  t.tau_s = at;
  t.relative_error = best;
  return t;
}

NoiseTerm not_found(const char* why) {
  NoiseTerm t;
  t.note = why;
  return t;
}

NoiseTerms axis_terms(const std::vector<AllanPoint>& p, Eigen::Index axis) {
  NoiseTerms terms;
  if (p.size() < 2) {
    const char* why = "record too short for an Allan deviation curve";
    terms.random_walk = terms.bias_instability = terms.rate_random_walk = not_found(why);
    return terms;
  }
  for (const AllanPoint& q : p) {
    if (!(q.adev(axis) > 0.0) || !std::isfinite(q.adev(axis))) {
      const char* why = "the Allan deviation is zero or not finite (a constant or broken record)";
      terms.random_walk = terms.bias_instability = terms.rate_random_walk = not_found(why);
      return terms;
    }
  }

  // Random walk: from the first point while the local slope stays -1/2 +- the band.
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i + 1 < p.size() && std::abs(slope(p, i, axis) + 0.5) <= slope_band;
       ++i) {
    if (used.empty()) used.push_back(i);
    used.push_back(i + 1);
  }
  terms.random_walk = used.empty()
                          ? not_found(
                                "no -1/2 slope at the shortest cluster times (another noise "
                                "dominates there)")
                          : read_line(p, used, axis, -0.5, 1.0);

  // Bias instability: the minimum, if it is not at either end of the curve.
  std::size_t lowest = 0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    if (p[i].adev(axis) < p[lowest].adev(axis)) lowest = i;
  }
  if (lowest + 1 == p.size()) {
    terms.bias_instability = not_found(
        "the curve still falls at the longest cluster time: record too short for the flat "
        "minimum");
  } else if (lowest == 0) {
    terms.bias_instability =
        not_found("the curve rises from the shortest cluster time: no flat minimum");
  } else {
    NoiseTerm& b = terms.bias_instability;
    b.found = true;
    b.value = p[lowest].adev(axis) / bias_instability_factor;
    b.tau_s = p[lowest].tau_s;
    b.relative_error = p[lowest].relative_error;
  }

  // Rate random walk: the points after the minimum reached by a slope of +1/2 +- the band.
  // Where the slope is only 0.35 the white noise still makes up 15 % of the variance, and the
  // many-cluster points that carry the line are those: the white part the random-walk line
  // found, N^2 / tau, is taken off them first.
  used.clear();
  std::vector<AllanPoint> rising = p;
  for (std::size_t i = lowest + 1; i < p.size(); ++i) {
    if (std::abs(slope(p, i - 1, axis) - 0.5) > slope_band) continue;
    if (terms.random_walk.found) {
      const double white = allan_variance_white(terms.random_walk.value, p[i].tau_s);
      const double left = p[i].adev(axis) * p[i].adev(axis) - white;
      if (!(left > 0.0)) continue;
      rising[i].adev(axis) = std::sqrt(left);
    }
    used.push_back(i);
  }
  terms.rate_random_walk = used.empty()
                               ? not_found(
                                     "no +1/2 slope after the minimum: record too short for rate "
                                     "random walk")
                               : read_line(rising, used, axis, 0.5, 3.0);
  return terms;
}

}  // namespace

std::array<NoiseTerms, 3> noise_terms(const std::vector<AllanPoint>& points) {
  return {axis_terms(points, 0), axis_terms(points, 1), axis_terms(points, 2)};
}

double allan_variance_white(double n, double tau) {
  return n * n / tau;
}

double allan_variance_rate_random_walk(double k, double tau) {
  return k * k * tau / 3.0;
}

double allan_variance_gauss_markov(double sigma, double tc, double tau) {
  // sigma^2 (tau) = Var(mean over tau) - Cov(two adjacent means) with R(t) = sigma^2 e^-|t|/tc
  // gives (sigma tc / tau)^2 f(x), f(x) = 2x - 3 + 4 e^-x - e^-2x, x = tau / tc (docs/
  // alignment.md). For small x the terms cancel to x^3: there the series
  // f = sum_{n >= 3} (-1)^n (4 - 2^n) x^n / n!, whose terms shrink fast for x < 1.
  const double x = tau / tc;
  double f = 0.0;
  if (x < 1.0) {
    double term = x * x * x / 6.0;  // x^n / n! for n = 3
    double power2 = 8.0;
    for (int n = 3; n < 40; ++n) {
      f += ((n % 2 == 0) ? 1.0 : -1.0) * (4.0 - power2) * term;
      term *= x / (n + 1);
      power2 *= 2.0;
    }
  } else {
    f = 2.0 * x - 3.0 + 4.0 * std::exp(-x) - std::exp(-2.0 * x);
  }
  const double r = sigma * tc / tau;
  return r * r * f;
}

}  // namespace alignment
