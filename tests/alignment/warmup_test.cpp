#include "alignment/warmup.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace {

using alignment::PowerHistory;
using alignment::SlopeUse;
using alignment::Status;
using alignment::ThermalConstants;
using alignment::WarmupRecord;

constexpr ThermalConstants unit{450.0, 1300.0};

TEST(WarmupLeft, FollowsThePowerHistoryFromAnUnknownStart) {
  // Nothing known: anything between warm and cold.
  auto left = alignment::warmup_left({}, unit);
  EXPECT_EQ(left.lo, 0.0);
  EXPECT_EQ(left.hi, 1.0);
  // Off for 4 h: cold within exp(-14400 / 1300) of the unknown warmth.
  left = alignment::warmup_left({{-14400.0}}, unit);
  EXPECT_NEAR(left.lo, 1.0 - std::exp(-14400.0 / 1300.0), 1e-15);
  EXPECT_EQ(left.hi, 1.0);
  // Then on for 30 min and off for 10 s: warmth 1 - exp(-1800 / 450) relaxed by exp(-10 / 1300).
  left = alignment::warmup_left({{-14400.0, 1800.0, -10.0}}, unit);
  const double warmth = (1.0 - std::exp(-1800.0 / 450.0)) * std::exp(-10.0 / 1300.0);
  EXPECT_NEAR(left.mid(), 1.0 - warmth, 1e-6);
  EXPECT_LT(left.hi - left.lo, 1e-6);
}

// Records of a unit whose warm-up bias is a k (u + curvature u^2) per axis, u the warm-up left,
// plus a level per record: cold starts at three ambients (the amplitude growing 0.3 %/deg C
// colder) and restarts after several off times, each off following 30 min on.
std::vector<WarmupRecord> exact_records(const ThermalConstants& truth, double curvature = 0.0) {
  const Eigen::Vector3d k(-3e-4, 2.5e-4, -5e-4);
  std::vector<WarmupRecord> records;
  for (const double ambient : {0.0, 20.0, 40.0}) {
    std::vector<PowerHistory> histories{{{-14400.0}}};
    for (const double off : {10.0, 300.0, 1200.0, 3600.0})
      histories.push_back({{-14400.0, 1800.0, -off}});
    for (const PowerHistory& h : histories) {
      WarmupRecord r;
      r.history = h;
      r.ambient_c = ambient;
      const double u0 = alignment::warmup_left(h, truth).mid();
      const Eigen::Vector3d level(1e-5 * ambient, -2e-5, 3e-6 * records.size());
      for (double t = 1.0; t < 1200.0; t += 2.0) {
        const double u = u0 * std::exp(-t / truth.on_tau_s);
        const double gain = 1.0 + 0.003 * (20.0 - ambient);
        r.bins.push_back({t, level + k * gain * (u + curvature * u * u), 400.0});
      }
      records.push_back(std::move(r));
    }
  }
  return records;
}

TEST(WarmupFit, FindsTheTimeConstantsTheCubicsAndTheAmbientTerms) {
  for (const ThermalConstants truth : {ThermalConstants{450.0, 1300.0}, {1800.0, 400.0}}) {
    const auto records = exact_records(truth);
    const alignment::WarmupFit fit = alignment::fit_warmup(records);
    ASSERT_EQ(fit.status, Status::ok);
    // A warm-up proportional to what is left, the search's own model: the constants to a few of
    // its last grid steps (0.1 %; it scores 20 s means of the bins), and the cubics and ambient
    // terms give the truth back.
    EXPECT_NEAR(fit.set.thermal.on_tau_s, truth.on_tau_s, 3e-3 * truth.on_tau_s);
    EXPECT_NEAR(fit.set.thermal.off_tau_s, truth.off_tau_s, 3e-3 * truth.off_tau_s);
    for (const double ambient : {0.0, 10.0, 40.0}) {
      for (const double u : {0.05, 0.5, 1.0}) {
        const double gain = 1.0 + 0.003 * (20.0 - ambient);
        const Eigen::Vector3d expected = Eigen::Vector3d(-3e-4, 2.5e-4, -5e-4) * gain * u;
        EXPECT_LT((fit.set.bias(u, ambient) - expected).cwiseAbs().maxCoeff(), 2e-7)
            << ambient << " " << u;
      }
    }
    EXPECT_EQ(fit.set.ambient_min_c, 0.0);
    EXPECT_EQ(fit.set.ambient_max_c, 40.0);
    EXPECT_NEAR(fit.levels[0](1), -2e-5, 1e-7);
    EXPECT_LT(fit.set.axes[2].rms_residual, 1e-7);
    // A refit near the constants finds them again.
    const alignment::WarmupFit again = alignment::fit_warmup(records, fit.set.thermal);
    ASSERT_EQ(again.status, Status::ok);
    EXPECT_NEAR(again.set.thermal.on_tau_s, fit.set.thermal.on_tau_s, 3e-3 * truth.on_tau_s);
  }
}

TEST(WarmupFit, TheCubicTakesTheShapeTheConstantsLeave) {
  // A warm-up bent by u^2 / 5: the first-order search finds constants a little off (the shape
  // pulls them), and the cubic, fitted with them, gives the bias back within 1.2 % of the
  // 250 micro-g warm-up (3e-5 m/s^2) over the whole range of u.
  const ThermalConstants truth{450.0, 1300.0};
  const alignment::WarmupFit fit = alignment::fit_warmup(exact_records(truth, 0.2));
  ASSERT_EQ(fit.status, Status::ok);
  EXPECT_NEAR(fit.set.thermal.on_tau_s, truth.on_tau_s, 0.15 * truth.on_tau_s);
  EXPECT_NEAR(fit.set.thermal.off_tau_s, truth.off_tau_s, 0.15 * truth.off_tau_s);
  for (const double ambient : {0.0, 10.0, 40.0}) {
    for (const double u : {0.05, 0.5, 1.0}) {
      const double gain = 1.0 + 0.003 * (20.0 - ambient);
      const Eigen::Vector3d expected =
          Eigen::Vector3d(-3e-4, 2.5e-4, -5e-4) * gain * (u + 0.2 * u * u);
      EXPECT_LT((fit.set.bias(u, ambient) - expected).cwiseAbs().maxCoeff(), 3e-5)
          << ambient << " " << u;
    }
  }
}

TEST(WarmupFit, RefusesRecordsThatCannotPinTheConstants) {
  EXPECT_EQ(alignment::fit_warmup({}).status, Status::empty_input);
  // Cold starts alone: one off time, nothing tells how the inner state relaxes.
  std::vector<WarmupRecord> cold;
  for (const auto& r : exact_records(unit)) {
    if (r.history.intervals_s.size() == 1) cold.push_back(r);
  }
  EXPECT_EQ(alignment::fit_warmup(cold).status, Status::too_few_distinct);
  auto bad = exact_records(unit);
  bad[3].bins[7].error(1) = std::nan("");
  EXPECT_EQ(alignment::fit_warmup(bad).status, Status::non_finite);
  // No warm-up at all: every pair of constants fits as well, and the search ends at an edge
  // or finds the regressors singular.
  auto flat = exact_records(unit);
  for (auto& r : flat) {
    for (auto& b : r.bins)
      b.error.setZero();
  }
  EXPECT_NE(alignment::fit_warmup(flat).status, Status::ok);
}

alignment::WarmupCompensation example_set() {
  alignment::WarmupCompensation w;
  w.thermal = unit;
  for (auto& c : w.axes) {
    c.k = {0.0, -3e-4, 0.0, 0.0};
    c.x_min = 0.0;
    c.x_max = 1.0;
  }
  w.ambient_ref_c = 20.0;
  w.ambient_min_c = 0.0;
  w.ambient_max_c = 40.0;
  return w;
}

TEST(SlopeUse, ToleratesTheChambersBandWithHysteresisAtTheEdge) {
  const auto w = example_set();
  const alignment::WarmupArgument cold{{1.0, 1.0}, 20.0};
  EXPECT_EQ(alignment::slope_use(w, cold, 0.01, 300.0), SlopeUse::applied);
  // Within the tolerance of either end, a reading high or low by the chamber's band.
  for (const double a : {-0.25, 40.25}) {
    EXPECT_EQ(alignment::slope_use(w, {{1.0, 1.0}, a}, 0.01, 300.0), SlopeUse::applied) << a;
  }
  EXPECT_EQ(alignment::slope_use(w, {{1.0, 1.0}, 40.35}, 0.01, 300.0), SlopeUse::ambient_outside);
  EXPECT_EQ(alignment::slope_use(w, {{1.0, 1.0}, -0.4}, 0.01, 300.0), SlopeUse::ambient_outside);
  // A series that left the domain comes back only a hysteresis inside the tolerance.
  EXPECT_EQ(alignment::slope_use(w, {{1.0, 1.0}, 40.25}, 0.01, 300.0, false),
            SlopeUse::ambient_outside);
  EXPECT_EQ(alignment::slope_use(w, {{1.0, 1.0}, 40.15}, 0.01, 300.0, false), SlopeUse::applied);
  EXPECT_TRUE(alignment::ambient_inside(w, 40.29, true));
  EXPECT_FALSE(alignment::ambient_inside(w, 40.21, false));
  EXPECT_NE(std::string(alignment::describe(SlopeUse::ambient_outside)), "");
  EXPECT_EQ(std::string(alignment::describe(SlopeUse::applied)), "");
}

TEST(SlopeUse, RefusesAWindowWhoseWarmupLeftIsNotKnown) {
  const auto w = example_set();
  // The bench saw the IMU off for 20 min only: somewhere between 60 % and all of its warm-up
  // is left, which moves the correction by tens of micro-g over the window.
  const auto left = alignment::warmup_left({{-1200.0}}, unit);
  EXPECT_EQ(alignment::slope_use(w, {left, 20.0}, 0.01, 300.0), SlopeUse::state_unknown);
  // An hour after that power-on, what is left either way is within the tolerance.
  EXPECT_EQ(alignment::slope_use(w, {left, 20.0}, 3600.0, 300.0), SlopeUse::applied);
  // A 4 h soak leaves it known.
  EXPECT_EQ(
      alignment::slope_use(w, {alignment::warmup_left({{-14400.0}}, unit), 20.0}, 0.01, 300.0),
      SlopeUse::applied);
}

}  // namespace
