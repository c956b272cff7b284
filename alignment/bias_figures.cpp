#include "alignment/bias_figures.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace alignment {

namespace {

// The regularized incomplete gamma functions P(a, x) and Q(a, x) = 1 - P, a > 0, x >= 0: P's
// series below x = a + 1 and Q's continued fraction above, where each converges fast (Numerical
// Recipes, 6.2), to the double's precision. Both are returned so that a tail is never formed
// as 1 - (something near 1).
struct GammaPQ {
  double p;
  double q;
};

GammaPQ gamma_pq(double a, double x) {
  if (x <= 0.0) return {0.0, 1.0};
  const double log_prefix = -x + a * std::log(x) - std::lgamma(a);
  constexpr double eps = 1e-16;
  constexpr int max_terms = 1000;
  if (x < a + 1.0) {
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < max_terms; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * eps) break;
    }
    const double p = sum * std::exp(log_prefix);
    return {p, 1.0 - p};
  }
  // Modified Lentz on Q's continued fraction.
  constexpr double tiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / tiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < max_terms; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < eps) break;
  }
  const double q = std::exp(log_prefix) * h;
  return {1.0 - q, q};
}

}  // namespace

double chi_square_quantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0) || !std::isfinite(dof)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double a = 0.5 * dof;
  // Bracket, then bisect: P is monotonic, and bisection to the last bit takes ~100 steps of a
  // function that costs microseconds; no starting guess can make it fail.
  // Below the median the lower tail P is compared with p, above it the upper tail Q with
  // 1 - p (exact in double there), so that both tails keep their relative precision.
  const bool upper = p > 0.5;
  const auto below = [&](double x) {
    const GammaPQ g = gamma_pq(a, 0.5 * x);
    return upper ? g.q > 1.0 - p : g.p < p;
  };
  double lo = 0.0;
  double hi = std::max(1.0, dof);
  while (below(hi))
    hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (below(mid)) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

Repeatability turn_on_repeatability(std::span<const Eigen::Vector3d> biases, double confidence) {
  Repeatability r;
  r.n = biases.size();
  if (!(confidence > 0.0 && confidence < 1.0)) {
    r.status = Status::invalid_config;
    return r;
  }
  if (biases.size() < 2) {
    r.status = Status::too_few_distinct;
    return r;
  }
  for (const Eigen::Vector3d& b : biases) {
    if (!b.allFinite()) {
      r.status = Status::non_finite;
      return r;
    }
  }
  const auto n = static_cast<double>(biases.size());
  for (const Eigen::Vector3d& b : biases)
    r.mean += b;
  r.mean /= n;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& b : biases)
    sq += (b - r.mean).cwiseAbs2();
  r.sigma = (sq / (n - 1.0)).cwiseSqrt();
  // (n - 1) s^2 / sigma^2 is chi-square with n - 1 degrees of freedom.
  const double dof = n - 1.0;
  const double upper = chi_square_quantile(0.5 * (1.0 + confidence), dof);
  const double lower = chi_square_quantile(0.5 * (1.0 - confidence), dof);
  r.sigma_low = r.sigma * std::sqrt(dof / upper);
  r.sigma_high = r.sigma * std::sqrt(dof / lower);
  return r;
}

WarmupTime warmup_time(std::span<const double> t_s, std::span<const Eigen::Vector3d> bias,
                       double band, double final_window_s) {
  WarmupTime w;
  if (t_s.empty() || t_s.size() != bias.size()) {
    w.status = Status::empty_input;
    return w;
  }
  if (!std::isfinite(band) || !std::isfinite(final_window_s) || !(band > 0.0) ||
      !(final_window_s > 0.0)) {
    w.status = Status::invalid_config;
    return w;
  }
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (!std::isfinite(t_s[i]) || !bias[i].allFinite()) {
      w.status = Status::non_finite;
      return w;
    }
    if (i > 0 && !(t_s[i] > t_s[i - 1])) {
      w.status = Status::irregular_interval;
      return w;
    }
  }
  const double end = t_s.back();
  std::size_t count = 0;
  for (std::size_t i = 0; i < t_s.size(); ++i) {
    if (t_s[i] >= end - final_window_s) {
      w.final_level += bias[i];
      ++count;
    }
  }
  w.final_level /= static_cast<double>(count);  // the last point is always in the window

  // The last point of any axis outside the band; the bias has settled from the next one.
  std::size_t outside = t_s.size();
  for (std::size_t i = t_s.size(); i-- > 0;) {
    if ((bias[i] - w.final_level).cwiseAbs().maxCoeff() > band) {
      outside = i;
      break;
    }
  }
  if (outside == t_s.size()) {
    w.settled = true;
    w.time_s = t_s.front();
    return w;
  }
  w.settled = end - t_s[outside] > final_window_s;
  w.time_s = outside + 1 < t_s.size() ? t_s[outside + 1] : end;
  return w;
}

}  // namespace alignment
