#include "alignment/warmup.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <Eigen/Cholesky>

namespace alignment {

WarmupLeft warmup_left(const PowerHistory& history, const ThermalConstants& constants) {
  // Both maps are increasing in w, so the bounds of the unknown start carry through.
  double w_lo = 0.0;
  double w_hi = 1.0;
  for (const double d : history.intervals_s) {
    if (d > 0.0) {
      const double keep = std::exp(-d / constants.on_tau_s);
      w_lo = 1.0 - (1.0 - w_lo) * keep;
      w_hi = 1.0 - (1.0 - w_hi) * keep;
    } else {
      const double keep = std::exp(d / constants.off_tau_s);
      w_lo *= keep;
      w_hi *= keep;
    }
  }
  return {1.0 - w_hi, 1.0 - w_lo};
}

Eigen::Vector3d WarmupCompensation::bias(double u, double ambient_c) const {
  const double delta = std::clamp(ambient_c, ambient_min_c, ambient_max_c) - ambient_ref_c;
  Eigen::Vector3d b;
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const Cubic& c = axes[axis];
    const double x = std::clamp(u, c.x_min, c.x_max);
    double sum = c.k[0];
    double power = 1.0;
    for (std::size_t j = 1; j <= 3; ++j) {
      power *= x;
      sum += (c.k[j] + ambient_k[axis][j - 1] * delta) * power;
    }
    b(static_cast<Eigen::Index>(axis)) = sum;
  }
  return b;
}

double WarmupCompensation::left_after(double at_power_on, double time_on_s) const {
  return at_power_on * std::exp(-std::max(time_on_s, 0.0) / thermal.on_tau_s);
}

const char* describe(SlopeUse use) noexcept {
  switch (use) {
    case SlopeUse::applied:
    case SlopeUse::no_set:
      return "";
    case SlopeUse::ambient_outside:
      return "eq. 16 not applied: the IMU's ambient (its temperature at power-on) is outside the "
             "ambients the set was fitted over";
    case SlopeUse::state_unknown:
      return "eq. 16 not applied: the IMU's power history does not tell how much warm-up is left";
  }
  return "";
}

bool ambient_inside(const WarmupCompensation& set, double ambient_c, bool was_inside) noexcept {
  const double outside =
      std::max({set.ambient_min_c - ambient_c, ambient_c - set.ambient_max_c, 0.0});
  const double allowed =
      was_inside ? ambient_tolerance_c : ambient_tolerance_c - ambient_hysteresis_c;
  return outside <= allowed;
}

SlopeUse slope_use(const WarmupCompensation& set, const WarmupArgument& argument,
                   double window_start_s, double window_s, bool was_inside) {
  const double a = argument.ambient_c;
  // The correction's change over the window, at either bound of the warm-up left.
  const auto change = [&](double u0) -> Eigen::Vector3d {
    return set.bias(set.left_after(u0, window_start_s), a) -
           set.bias(set.left_after(u0, window_start_s + window_s), a);
  };
  const Eigen::Vector3d most = change(argument.at_power_on.hi);
  // With so little warm-up left that even its largest correction is within the tolerance,
  // neither the ambient nor the history can make it wrong by more.
  if (most.cwiseAbs().maxCoeff() <= warmup_state_tolerance_mps2) return SlopeUse::applied;
  if (!ambient_inside(set, a, was_inside)) return SlopeUse::ambient_outside;
  const Eigen::Vector3d spread = most - change(argument.at_power_on.lo);
  if (!(0.5 * spread.cwiseAbs().maxCoeff() <= warmup_state_tolerance_mps2))
    return SlopeUse::state_unknown;
  return SlopeUse::applied;
}

namespace {

// The ambient terms' regressors are (ambient - ref) / scale times u^j: of the size of u^j.
constexpr double ambient_scale_c = 20.0;

// The solution of the linear part for one pair of time constants.
struct Solution {
  double cost = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd beta;                 // regressors x axes
  std::vector<Eigen::Vector3d> levels;  // per record
};

// Which powers of u the model has (1: u alone; 3: the cubic) and whether each has its ambient
// term.
struct Model {
  Eigen::Index degree = 3;
  bool ambient = false;
  Eigen::Index size() const { return ambient ? 2 * degree : degree; }
};

// At most six regressors: fixed-size storage, no allocation per bin.
constexpr int max_regressors = 6;
using Regressors = Eigen::Matrix<double, max_regressors, 1>;
using Normal = Eigen::Matrix<double, max_regressors, max_regressors>;
using Moments = Eigen::Matrix<double, max_regressors, 3>;

// The regressors of one bin: u .. u^degree and, with the ambient terms, the same times the
// scaled ambient; the rest zero.
Regressors regressors(double u, double delta, const Model& m) {
  Regressors x = Regressors::Zero();
  double power = 1.0;
  for (Eigen::Index j = 0; j < m.degree; ++j) {
    power *= u;
    x(j) = power;
    if (m.ambient) x(m.degree + j) = power * delta;
  }
  return x;
}

// Weighted least squares of every axis on the regressors, each record with its own level: the
// normal equations of the regressors less their per-record weighted means.
Solution solve(std::span<const WarmupRecord> records, const ThermalConstants& c, double ref,
               const Model& model) {
  const Eigen::Index p = model.size();
  Normal a = Normal::Zero();
  Moments b = Moments::Zero();
  Eigen::Vector3d yy = Eigen::Vector3d::Zero();
  struct Sums {
    double w = 0.0;
    Regressors x = Regressors::Zero();
    Eigen::Vector3d y = Eigen::Vector3d::Zero();
  };
  std::vector<Sums> sums(records.size());
  for (std::size_t r = 0; r < records.size(); ++r) {
    const WarmupRecord& record = records[r];
    const double u0 = warmup_left(record.history, c).mid();
    const double delta = (record.ambient_c - ref) / ambient_scale_c;
    Sums& s = sums[r];
    Normal xx = Normal::Zero();
    Moments xy = Moments::Zero();
    Eigen::Vector3d y2 = Eigen::Vector3d::Zero();
    for (const WarmupBin& bin : record.bins) {
      const Regressors x = regressors(u0 * std::exp(-bin.t_s / c.on_tau_s), delta, model);
      s.w += bin.weight;
      s.x += bin.weight * x;
      s.y += bin.weight * bin.error;
      xx.selfadjointView<Eigen::Lower>().rankUpdate(x, bin.weight);
      xy.noalias() += bin.weight * x * bin.error.transpose();
      y2 += bin.weight * bin.error.cwiseProduct(bin.error);
    }
    if (!(s.w > 0.0)) continue;
    a += Normal(xx.selfadjointView<Eigen::Lower>()) - s.x * s.x.transpose() / s.w;
    b += xy - s.x * s.y.transpose() / s.w;
    yy += y2 - s.y.cwiseProduct(s.y) / s.w;
  }
  Solution out;
  const Eigen::MatrixXd normal = a.topLeftCorner(p, p);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
  const Eigen::VectorXd d = ldlt.vectorD().cwiseAbs();
  if (ldlt.info() != Eigen::Success || !(d.minCoeff() > 1e-12 * d.maxCoeff())) return out;
  const Eigen::MatrixXd moments = b.topRows(p);
  out.beta = ldlt.solve(moments);
  out.cost = 0.0;
  for (Eigen::Index k = 0; k < 3; ++k)
    out.cost += yy(k) - moments.col(k).dot(out.beta.col(k));
  for (const Sums& s : sums) {
    out.levels.push_back(s.w > 0.0
                             ? Eigen::Vector3d((s.y - out.beta.transpose() * s.x.head(p)) / s.w)
                             : Eigen::Vector3d::Zero());
  }
  return out;
}

// The records with their bins merged into spans of at least `span_s`: what the search of the
// constants scores, ten times fewer bins. Within 20 s the warm-up's exponential is a straight
// line to 1e-4 of itself for any time constant over 300 s, so the merged means lose nothing the
// search can see.
std::vector<WarmupRecord> merged(std::span<const WarmupRecord> records, double span_s) {
  std::vector<WarmupRecord> out;
  for (const WarmupRecord& r : records) {
    WarmupRecord m;
    m.history = r.history;
    m.ambient_c = r.ambient_c;
    WarmupBin sum;
    double first_t = 0.0;
    for (const WarmupBin& b : r.bins) {
      if (sum.weight == 0.0) first_t = b.t_s;
      sum.t_s += b.weight * b.t_s;
      sum.error += b.weight * b.error;
      sum.weight += b.weight;
      if (b.t_s - first_t >= span_s) {
        m.bins.push_back({sum.t_s / sum.weight, sum.error / sum.weight, sum.weight});
        sum = WarmupBin{};
      }
    }
    if (sum.weight > 0.0)
      m.bins.push_back({sum.t_s / sum.weight, sum.error / sum.weight, sum.weight});
    out.push_back(std::move(m));
  }
  return out;
}

// The best pair on a log grid of n x n points `step` apart (in ln s) about `centre`.
struct GridBest {
  double ln_on = 0.0;
  double ln_off = 0.0;
  double cost = std::numeric_limits<double>::infinity();
  bool at_edge = false;
};

// The box the constants are searched in [ln s].
struct Box {
  double on_lo = std::log(min_thermal_tau_s);
  double on_hi = std::log(max_thermal_tau_s);
  double off_lo = std::log(min_thermal_tau_s);
  double off_hi = std::log(max_thermal_tau_s);
};

template <class Cost>
GridBest search(const Cost& cost, double ln_on, double ln_off, double step, int half,
                const Box& box = {}) {
  GridBest best;
  int best_i = 0;
  int best_j = 0;
  for (int i = -half; i <= half; ++i) {
    for (int j = -half; j <= half; ++j) {
      const double on = std::clamp(ln_on + i * step, box.on_lo, box.on_hi);
      const double off = std::clamp(ln_off + j * step, box.off_lo, box.off_hi);
      const double c = cost(std::exp(on), std::exp(off));
      if (c < best.cost) {
        best = {on, off, c, false};
        best_i = i;
        best_j = j;
      }
    }
  }
  best.at_edge = std::abs(best_i) == half || std::abs(best_j) == half;
  return best;
}

}  // namespace

WarmupFit fit_warmup(std::span<const WarmupRecord> records,
                     const std::optional<ThermalConstants>& near) {
  WarmupFit fit;
  if (records.empty()) {
    fit.status = Status::empty_input;
    return fit;
  }
  std::set<long long> off_times;
  double ambient_lo = std::numeric_limits<double>::infinity();
  double ambient_hi = -ambient_lo;
  // The ambients of the records after at least half an hour off: their power-on temperature is
  // their chamber's within a fraction of their self-heating.
  double soaked_lo = ambient_lo;
  double soaked_hi = ambient_hi;
  double ambient_sum = 0.0;
  std::size_t points = 0;
  for (const WarmupRecord& r : records) {
    bool finite = std::isfinite(r.ambient_c);
    for (const double d : r.history.intervals_s)
      finite = finite && std::isfinite(d);
    for (const WarmupBin& b : r.bins)
      finite = finite && std::isfinite(b.t_s) && b.error.allFinite() && std::isfinite(b.weight);
    if (!finite) {
      fit.status = Status::non_finite;
      return fit;
    }
    if (!r.history.intervals_s.empty() && r.history.intervals_s.back() < 0.0)
      off_times.insert(std::llround(-r.history.intervals_s.back()));
    ambient_lo = std::min(ambient_lo, r.ambient_c);
    ambient_hi = std::max(ambient_hi, r.ambient_c);
    if (!r.history.intervals_s.empty() && r.history.intervals_s.back() <= -1800.0) {
      soaked_lo = std::min(soaked_lo, r.ambient_c);
      soaked_hi = std::max(soaked_hi, r.ambient_c);
    }
    ambient_sum += r.ambient_c;
    points += r.bins.size();
  }
  if (off_times.size() < 2) {
    fit.status = Status::too_few_distinct;
    return fit;
  }
  const double ref = ambient_sum / static_cast<double>(records.size());
  // The constants are searched with the warm-up proportional to what is left of it (the
  // physics of a first-order heat path): with the cubic's freedom, a longer powered time
  // constant and a bent cubic fit a record's 30 minutes nearly alike. The cubic then takes the
  // shape the constants leave.
  // Ambient terms where the soaked records' ambients differ (a restart's residual self-heating
  // is no ambient to fit).
  const bool ambient = soaked_hi - soaked_lo > 1.0;
  const Model search_model{1, ambient};
  const Model model{3, ambient};
  const std::vector<WarmupRecord> coarse = merged(records, 20.0);
  const auto cost = [&](double on, double off) {
    return solve(coarse, {on, off}, ref, search_model).cost;
  };

  // A coarse grid over the whole range (or about the constants of a refit of nearly the same
  // records), then 3 x 3 grids about the best point: moved while the best is on their edge,
  // halved while it is inside, down to 0.1 % of either constant.
  constexpr int coarse_half = 8;
  const double lo = std::log(min_thermal_tau_s);
  const double hi = std::log(max_thermal_tau_s);
  double step = (hi - lo) / (2 * coarse_half);
  GridBest best;
  // A refit of nearly the same records stays within a factor of two of their constants.
  Box box;
  if (near) {
    step /= 4.0;
    const double two = std::log(2.0);
    box = {std::max(box.on_lo, std::log(near->on_tau_s) - two),
           std::min(box.on_hi, std::log(near->on_tau_s) + two),
           std::max(box.off_lo, std::log(near->off_tau_s) - two),
           std::min(box.off_hi, std::log(near->off_tau_s) + two)};
    best = search(cost, std::log(near->on_tau_s), std::log(near->off_tau_s), step, 2, box);
  } else {
    best = search(cost, 0.5 * (lo + hi), 0.5 * (lo + hi), step, coarse_half);
    const double edge = 0.5 * step;
    if (best.ln_on < lo + edge || best.ln_on > hi - edge || best.ln_off < lo + edge ||
        best.ln_off > hi - edge) {
      fit.status = Status::ill_conditioned;
      return fit;
    }
  }
  // Moved while the best is on the grid's edge, halved while it is inside.
  const auto refine = [](const auto& f, GridBest from, double from_step, const Box& within) {
    for (int moves = 0; from_step > 1e-3 && moves < 60; ++moves) {
      const GridBest next = search(f, from.ln_on, from.ln_off, from_step, 1, within);
      if (next.cost <= from.cost) from = next;
      if (!next.at_edge) from_step /= 2.0;
    }
    return from;
  };
  best = refine(cost, best, step, box);
  // Then the cubic's own score, within a factor of 1.35 either way of those constants: the
  // shape may move them that far, no further (beyond, a bent cubic trades with a longer
  // constant).
  const double third = std::log(1.35);
  const Box near_box{
      std::max(box.on_lo, best.ln_on - third), std::min(box.on_hi, best.ln_on + third),
      std::max(box.off_lo, best.ln_off - third), std::min(box.off_hi, best.ln_off + third)};
  const auto full_cost = [&](double on, double off) {
    return solve(coarse, {on, off}, ref, model).cost;
  };
  GridBest start = best;
  start.cost = full_cost(std::exp(best.ln_on), std::exp(best.ln_off));
  best = refine(full_cost, start, third / 4.0, near_box);
  WarmupCompensation& set = fit.set;
  set.thermal = {std::exp(best.ln_on), std::exp(best.ln_off)};
  const Solution s = solve(records, set.thermal, ref, model);
  if (!std::isfinite(s.cost)) {
    fit.status = Status::ill_conditioned;
    return fit;
  }
  fit.levels = s.levels;
  fit.cost = s.cost;
  set.ambient_ref_c = ref;
  // The ambient domain is every record's: a restart's is its chamber's plus what is left of its
  // self-heating, as a warm start's is.
  set.ambient_min_c = ambient_lo;
  set.ambient_max_c = ambient_hi;
  double u_max = 0.0;
  for (const WarmupRecord& r : records)
    u_max = std::max(u_max, warmup_left(r.history, set.thermal).mid());
  for (std::size_t axis = 0; axis < 3; ++axis) {
    Cubic& c = set.axes[axis];
    const auto k = static_cast<Eigen::Index>(axis);
    c.k = {0.0, s.beta(0, k), s.beta(1, k), s.beta(2, k)};
    for (std::size_t j = 0; j < 3 && ambient; ++j)
      set.ambient_k[axis][j] = s.beta(static_cast<Eigen::Index>(3 + j), k) / ambient_scale_c;
    c.x_min = 0.0;
    c.x_max = u_max;
    c.points = points;
  }
  // Residuals per axis, against the fitted levels.
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  Eigen::Vector3d worst = Eigen::Vector3d::Zero();
  double weight = 0.0;
  for (std::size_t r = 0; r < records.size(); ++r) {
    const std::vector<Eigen::Vector3d> res = warmup_residuals(set, records[r], s.levels[r]);
    for (std::size_t i = 0; i < res.size(); ++i) {
      sq += records[r].bins[i].weight * res[i].cwiseProduct(res[i]);
      worst = worst.cwiseMax(res[i].cwiseAbs());
      weight += records[r].bins[i].weight;
    }
  }
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const auto k = static_cast<Eigen::Index>(axis);
    set.axes[axis].rms_residual = weight > 0.0 ? std::sqrt(sq(k) / weight) : 0.0;
    set.axes[axis].max_residual = worst(k);
  }
  return fit;
}

std::vector<Eigen::Vector3d> warmup_residuals(const WarmupCompensation& set,
                                              const WarmupRecord& record,
                                              const Eigen::Vector3d& level) {
  const double u0 = warmup_left(record.history, set.thermal).mid();
  std::vector<Eigen::Vector3d> out;
  out.reserve(record.bins.size());
  for (const WarmupBin& bin : record.bins) {
    out.push_back(bin.error - level - set.bias(set.left_after(u0, bin.t_s), record.ambient_c));
  }
  return out;
}

}  // namespace alignment
