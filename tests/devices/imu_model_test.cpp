#include "devices/sim/imu_model.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "alignment/attitude.hpp"
#include "devices/sim/simulated_bench.hpp"

namespace {

using alignment::deg;
using alignment::g0;
using devices::sim::ImuErrorModel;
using devices::sim::ImuModel;
using Eigen::Vector3d;

const alignment::Site site{29.5 * deg, 300.0};
constexpr double rate_hz = 200.0;
constexpr double dt = 1.0 / rate_hz;

TEST(ImuModel, AnIdealImuAtRestSensesTheEarthRateAndGravity) {
  const alignment::Euler truth{47.0 * deg, 4.0 * deg, -12.0 * deg};
  const Eigen::Matrix3d c_bn = alignment::dcm_from_euler(truth);
  ImuModel imu(ImuErrorModel::ideal(), site, rate_hz, 1, 20.0);
  imu.set_power(true);
  const auto s = imu.sample(c_bn, 20.0);
  const Vector3d w = c_bn.transpose() * alignment::earth_rate_n(site);
  const Vector3d f = c_bn.transpose() * alignment::static_specific_force_n(site);
  EXPECT_NEAR((s.dtheta / dt - w).norm(), 0.0, 1e-18);
  EXPECT_NEAR((s.dv / dt - f).norm(), 0.0, 1e-13);
  EXPECT_DOUBLE_EQ(s.t_s, dt);
}

TEST(ImuModel, ScaleFactorsAndMisalignmentsActOnTheTrueInputs) {
  // Only the triads' k errors on: each output is (I + k) times what the body senses, at any
  // attitude, and the defaults are the documented navigation-grade sizes.
  ImuErrorModel model = ImuErrorModel::ideal();
  model.accel_k = ImuErrorModel::default_accel_k();
  model.gyro_k = ImuErrorModel::default_gyro_k();
  EXPECT_LT(model.accel_k.cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_GT(model.accel_k.cwiseAbs().minCoeff(), 1e-6);
  EXPECT_LT(model.gyro_k.cwiseAbs().maxCoeff(), 5e-5);
  EXPECT_GT(model.gyro_k.cwiseAbs().minCoeff(), 1e-6);
  const Eigen::Matrix3d c_bn = alignment::dcm_from_euler({47.0 * deg, 80.0 * deg, -12.0 * deg});
  ImuModel imu(model, site, rate_hz, 1, 20.0);
  imu.set_power(true);
  const auto s = imu.sample(c_bn, 20.0);
  const Vector3d w = c_bn.transpose() * alignment::earth_rate_n(site);
  const Vector3d f = c_bn.transpose() * alignment::static_specific_force_n(site);
  const Eigen::Matrix3d i3 = Eigen::Matrix3d::Identity();
  EXPECT_NEAR((s.dtheta / dt - (i3 + model.gyro_k) * w).norm(), 0.0, 1e-18);
  EXPECT_NEAR((s.dv / dt - (i3 + model.accel_k) * f).norm(), 0.0, 1e-13);
  // They are errors the size of a bias a bench calibration finds: tens of micro-g, not zero.
  EXPECT_GT((s.dv / dt - f).norm(), 10e-6 * g0);
}

TEST(ImuModel, IsDeterministicForASeed) {
  const Eigen::Matrix3d c_bn = alignment::dcm_from_euler({1.0, 0.0, 0.0});
  ImuModel a(ImuErrorModel{}, site, rate_hz, 42, 20.0);
  ImuModel b(ImuErrorModel{}, site, rate_hz, 42, 20.0);
  ImuModel c(ImuErrorModel{}, site, rate_hz, 43, 20.0);
  a.set_power(true);
  b.set_power(true);
  c.set_power(true);
  for (int k = 0; k < 100; ++k) {
    const auto sa = a.sample(c_bn, 20.0);
    const auto sb = b.sample(c_bn, 20.0);
    const auto sc = c.sample(c_bn, 20.0);
    ASSERT_EQ(sa.dtheta, sb.dtheta);
    ASSERT_EQ(sa.dv, sb.dv);
    ASSERT_NE(sa.dv, sc.dv);
  }
}

TEST(ImuModel, DrawsFreshTurnOnErrorsWithTheConfiguredSpread) {
  ImuErrorModel model;
  ImuModel imu(model, site, rate_hz, 5, 20.0);
  constexpr int turn_ons = 4000;
  Vector3d drift_sq = Vector3d::Zero();
  Vector3d bias_sq = Vector3d::Zero();
  Vector3d previous = Vector3d::Zero();
  for (int i = 0; i < turn_ons; ++i) {
    imu.set_power(true);
    EXPECT_NE(imu.gyro_drift(), previous);
    previous = imu.gyro_drift();
    drift_sq += imu.gyro_drift().cwiseAbs2();
    bias_sq += imu.turn_on_bias().cwiseAbs2();
    imu.set_power(false);
  }
  // The rms of 4000 normal draws is within 1/sqrt(2n) = 1.1 % of sigma; 4 % is 3.5 sigma.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(std::sqrt(drift_sq(k) / turn_ons), model.gyro_drift_sigma,
                0.04 * model.gyro_drift_sigma);
    EXPECT_NEAR(std::sqrt(bias_sq(k) / turn_ons), model.accel_bias_sigma,
                0.04 * model.accel_bias_sigma);
  }
}

TEST(ImuModel, WhiteNoiseHasTheConfiguredRandomWalks) {
  ImuErrorModel model = ImuErrorModel::ideal();
  model.angle_random_walk = ImuErrorModel{}.angle_random_walk;
  model.velocity_random_walk = ImuErrorModel{}.velocity_random_walk;
  ImuModel imu(model, site, rate_hz, 9, 20.0);
  imu.set_power(true);
  const Eigen::Matrix3d c_bn = Eigen::Matrix3d::Identity();
  const Vector3d w = alignment::earth_rate_n(site) * dt;
  const Vector3d f = alignment::static_specific_force_n(site) * dt;
  constexpr int n = 100000;
  Vector3d gyro_sq = Vector3d::Zero();
  Vector3d accel_sq = Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const auto s = imu.sample(c_bn, 20.0);
    gyro_sq += (s.dtheta - w).cwiseAbs2();
    accel_sq += (s.dv - f).cwiseAbs2();
  }
  // Per-sample sigma is RW * sqrt(dt); 1e5 draws know it to 0.22 %, so 1 % is 4.5 sigma.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(std::sqrt(gyro_sq(k) / n), model.angle_random_walk * std::sqrt(dt),
                0.01 * model.angle_random_walk * std::sqrt(dt));
    EXPECT_NEAR(std::sqrt(accel_sq(k) / n), model.velocity_random_walk * std::sqrt(dt),
                0.01 * model.velocity_random_walk * std::sqrt(dt));
  }
}

TEST(ImuModel, ThermalBiasSpansThePapersFullRangeFigures) {
  ImuErrorModel model;
  ImuModel imu(model, site, rate_hz, 1, 20.0);
  Vector3d lo = Vector3d::Constant(1e9);
  Vector3d hi = Vector3d::Constant(-1e9);
  for (double t = -40.0; t <= 60.0; t += 0.5) {
    lo = lo.cwiseMin(imu.thermal_bias(t));
    hi = hi.cwiseMax(imu.thermal_bias(t));
  }
  const Vector3d span_mg = (hi - lo) / (1e-3 * g0);
  EXPECT_NEAR(span_mg.x(), 3.7, 1e-9);
  EXPECT_NEAR(span_mg.y(), 8.5, 1e-9);
  EXPECT_NEAR(span_mg.z(), 6.5, 1e-9);
  EXPECT_NEAR(imu.thermal_bias(model.thermal_reference_c).norm(), 0.0, 1e-18);
}

// The paper's IMU with the nominal warm-up of every turn-on: no spread of its amplitude or time
// constant (the ambient dependence stays, and is nil at its 20 deg C reference).
ImuErrorModel nominal_warmup() {
  ImuErrorModel m;
  m.warmup_amplitude_spread = 0.0;
  m.warmup_tau_spread = 0.0;
  return m;
}

// Powered for an hour, the way a warm start is preheated (the warm-up is gone to exp(-7.2)).
void preheat(ImuModel& imu, double ambient_c) {
  imu.set_power(true);
  imu.advance(3600.0, ambient_c);
}

TEST(ImuModel, ColdStartWarmsUpAndAWarmStartDoesNot) {
  const ImuErrorModel model = nominal_warmup();
  ImuModel imu(model, site, rate_hz, 1, 20.0);
  imu.set_power(true);
  const Vector3d at_power_on = imu.warmup_bias();
  imu.advance(300.0, 20.0);
  EXPECT_NEAR((imu.warmup_bias() - at_power_on - model.warmup_change).norm(), 0.0, 1e-15);
  // Self-heating: a first-order lag towards its rise above the case.
  EXPECT_NEAR(imu.sensor_temp_c() - 20.0,
              model.self_heating_c * (1.0 - std::exp(-300.0 / model.self_heating_tau_s)), 1e-12);

  imu.advance(3300.0, 20.0);  // an hour after power-on
  const Vector3d at_warm = imu.warmup_bias();
  imu.advance(300.0, 20.0);
  // exp(-3600 / 500) of the transient is left: under 1e-6 g of change in the next 5 minutes.
  EXPECT_LT((imu.warmup_bias() - at_warm).cwiseAbs().maxCoeff(), 1e-6 * g0);
}

TEST(ImuModel, TheWarmUpFollowsTheInnerStateNotTheTimeSincePowerOn) {
  const ImuErrorModel model = nominal_warmup();
  // The 5-minute change after `off_s` unpowered, from a warm IMU: the inner state relaxes as
  // exp(-off / warmup_off_tau_s), so u0 = 1 - that of it is left, and the bias follows the
  // shape g(u) = u (1 + curvature (u - 1)) of the deficit: the 5 minutes take it from g(u0) to
  // g(u0 e), e = exp(-300 / warmup_tau_s), against 1 - g(e) for a cold start.
  const auto change_after_off = [&](double off_s) {
    ImuModel imu(model, site, rate_hz, 3, 20.0);
    preheat(imu, 20.0);
    imu.set_power(false);
    imu.advance(off_s, 20.0);
    imu.set_power(true);
    const Vector3d start = imu.warmup_bias();
    imu.advance(300.0, 20.0);
    return Vector3d(imu.warmup_bias() - start);
  };
  // What an hour's preheat leaves of the transient, exp(-3600 / 500) = 7e-4, stays in the
  // inner state and is the tolerance of each case (relative to the full change).
  const double left = std::exp(-3600.0 / model.warmup_tau_s);
  const auto g = [&](double u) { return u * (1.0 + model.warmup_curvature * (u - 1.0)); };
  const double e = std::exp(-300.0 / model.warmup_tau_s);
  for (const double off_s : {10.0, 300.0, 14400.0}) {
    const double u0 = 1.0 - std::exp(-off_s / model.warmup_off_tau_s);
    const double expected = (g(u0) - g(u0 * e)) / (1.0 - g(e));
    const Vector3d change = change_after_off(off_s);
    for (Eigen::Index k = 0; k < 3; ++k) {
      EXPECT_NEAR(change(k) / model.warmup_change(k), expected, left)
          << "after " << off_s << " s off, axis " << k;
    }
  }
  // A 10 s restart: under 2 % of a cold start's warm-up (a few micro-g, not 1e-4 g).
  EXPECT_LT(change_after_off(10.0).cwiseAbs().maxCoeff(), 4e-6 * g0);
}

TEST(ImuModel, TheWarmUpVariesFromTurnOnToTurnOnAndWithTheAmbient) {
  const ImuErrorModel model;
  // The amplitude of each turn-on from a full soak, relative to the nominal one: its mean is
  // 1 + coefficient * (20 - ambient) and its spread the configured one. 3000 turn-ons give
  // the spread to 1.3 % of itself and the mean to 0.13 %: 4 of those sigmas are the tolerances.
  const auto amplitudes = [&](double ambient_c) {
    ImuModel imu(model, site, rate_hz, 11, ambient_c);
    std::vector<double> a;
    for (int i = 0; i < 3000; ++i) {
      imu.set_power(true);
      // At power-on from a soak the bias is the whole amplitude: the nominal one is the
      // 5-minute change over 1 - g(exp(-300 / tau)).
      const double e = std::exp(-300.0 / model.warmup_tau_s);
      const double g_e = e * (1.0 + model.warmup_curvature * (e - 1.0));
      a.push_back(imu.warmup_bias()(1) / -(model.warmup_change(1) / (1.0 - g_e)));
      imu.set_power(false);
      imu.advance(100.0 * model.warmup_off_tau_s, ambient_c);  // soaked again
    }
    return a;
  };
  for (const double ambient : {20.0, 0.0, 40.0}) {
    const std::vector<double> a = amplitudes(ambient);
    double mean = 0.0;
    for (const double x : a)
      mean += x;
    mean /= static_cast<double>(a.size());
    double sq = 0.0;
    for (const double x : a)
      sq += (x - mean) * (x - mean);
    const double below = 20.0 - ambient;
    const double factor = 1.0 + model.warmup_ambient_coefficient * below +
                          model.warmup_ambient_curvature * below * below;
    const double spread = std::sqrt(sq / static_cast<double>(a.size() - 1)) / factor;
    EXPECT_NEAR(mean, factor, 4.0 * 0.0013 * factor) << ambient;
    EXPECT_NEAR(spread, model.warmup_amplitude_spread, 4.0 * 0.013 * spread) << ambient;
  }
}

TEST(ImuModel, SlowDriftsAreGaussMarkovAndARateRandomWalk) {
  ImuErrorModel model;
  model.gyro_rate_random_walk = 0.0;  // the Gauss-Markov part alone first
  ImuModel imu(model, site, rate_hz, 21, 20.0);
  // Over 4000 turn-ons the drawn state has the stationary spread, and one correlation time
  // later it is correlated with itself by 1/e; a correlation from 4000 pairs is known to
  // about 1/sqrt(4000) = 0.016, a spread to 1.1 %: 4 of those are the tolerances.
  constexpr int n = 4000;
  double s00 = 0.0;
  double s01 = 0.0;
  double s11 = 0.0;
  double a00 = 0.0;
  for (int i = 0; i < n; ++i) {
    imu.set_power(true);
    const double x0 = imu.gyro_slow_drift()(0);
    a00 += imu.accel_slow_bias()(2) * imu.accel_slow_bias()(2);
    imu.advance(model.gyro_instability_tau_s, 20.0);
    const double x1 = imu.gyro_slow_drift()(0);
    s00 += x0 * x0;
    s01 += x0 * x1;
    s11 += x1 * x1;
    imu.set_power(false);
  }
  const double sigma = model.gyro_instability_sigma;
  EXPECT_NEAR(std::sqrt(s00 / n), sigma, 4.0 * 0.011 * sigma);
  EXPECT_NEAR(std::sqrt(s11 / n), sigma, 4.0 * 0.011 * sigma);
  EXPECT_NEAR(s01 / std::sqrt(s00 * s11), std::exp(-1.0), 4.0 * 0.016);
  EXPECT_NEAR(std::sqrt(a00 / n), model.accel_instability_sigma,
              4.0 * 0.011 * model.accel_instability_sigma);

  // The rate random walk alone: from zero at every turn-on, a spread of q sqrt(T) after T.
  ImuErrorModel walk = ImuErrorModel::ideal();
  walk.gyro_rate_random_walk = ImuErrorModel{}.gyro_rate_random_walk;
  ImuModel w(walk, site, rate_hz, 22, 20.0);
  double sq = 0.0;
  for (int i = 0; i < n; ++i) {
    w.set_power(true);
    EXPECT_EQ(w.gyro_slow_drift()(1), 0.0);
    w.advance(3600.0, 20.0);
    sq += w.gyro_slow_drift()(1) * w.gyro_slow_drift()(1);
    w.set_power(false);
  }
  const double expected = walk.gyro_rate_random_walk * std::sqrt(3600.0);
  EXPECT_NEAR(std::sqrt(sq / n), expected, 4.0 * 0.011 * expected);
}

TEST(ImuModel, TheNthTurnOnDrawsTheSameErrorsWhateverCameBefore) {
  // Warm and restart starts of one seed share their aligned turn-on (docs/imu-model.md):
  // however long the IMU was powered or off before, the second turn-on draws the same errors.
  ImuModel a(ImuErrorModel{}, site, rate_hz, 31, 20.0);
  ImuModel b(ImuErrorModel{}, site, rate_hz, 31, 20.0);
  a.set_power(true);
  b.set_power(true);
  a.advance(3600.0, 20.0);
  for (int k = 0; k < 1000; ++k)
    b.sample(Eigen::Matrix3d::Identity(), 20.0);
  a.set_power(false);
  b.set_power(false);
  a.advance(10.0, 20.0);
  b.advance(7200.0, 20.0);
  a.set_power(true);
  b.set_power(true);
  EXPECT_EQ(a.gyro_drift(), b.gyro_drift());
  EXPECT_EQ(a.turn_on_bias(), b.turn_on_bias());
}

TEST(ImuModel, EmitsNothingUnpoweredAndRestartsItsCounterAtPowerOn) {
  ImuModel imu(ImuErrorModel::ideal(), site, rate_hz, 1, 20.0);
  const Eigen::Matrix3d c_bn = Eigen::Matrix3d::Identity();
  EXPECT_THROW(imu.sample(c_bn, 20.0), std::logic_error);
  imu.set_power(true);
  for (int k = 1; k <= 10; ++k)
    EXPECT_DOUBLE_EQ(imu.sample(c_bn, 20.0).t_s, k * dt);
  imu.set_power(false);
  EXPECT_THROW(imu.sample(c_bn, 20.0), std::logic_error);
  imu.set_power(true);
  EXPECT_DOUBLE_EQ(imu.sample(c_bn, 20.0).t_s, dt);
}

TEST(ImuModel, CaseAndSensorFollowTheAirWithTheirLags) {
  ImuErrorModel model;
  ImuModel imu(model, site, rate_hz, 1, 20.0);
  imu.advance(model.case_tau_s, -40.0);
  // One time constant: 1 - 1/e of the step.
  EXPECT_NEAR(imu.case_temp_c(), -40.0 + 60.0 / std::exp(1.0), 1e-9);
  imu.advance(20.0 * model.case_tau_s, -40.0);
  EXPECT_NEAR(imu.sensor_temp_c(), -40.0, 1e-6);  // unpowered: no self-heating
  imu.set_power(true);
  imu.advance(20.0 * model.self_heating_tau_s, -40.0);
  EXPECT_NEAR(imu.sensor_temp_c(), -40.0 + model.self_heating_c, 1e-6);
}

}  // namespace

namespace {

TEST(ImuModel, AUnitIsDrawnWithinItsRangesAndTheConfigSetsItsConstants) {
  // docs/imu-model.md, "Units": every drawn constant within its range, the same seed the same
  // unit, and no two of the time constants equal.
  const ImuErrorModel shipped;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const ImuErrorModel m = shipped.drawn_unit(seed);
    EXPECT_GE(m.self_heating_tau_s, 400.0);
    EXPECT_LE(m.self_heating_tau_s, 700.0);
    EXPECT_GE(m.self_heating_c, 0.7);
    EXPECT_LE(m.self_heating_c, 2.0);
    for (const double tau : {m.warmup_tau_s, m.warmup_off_tau_s}) {
      EXPECT_GE(tau / m.self_heating_tau_s, 0.5 - 1e-12);
      EXPECT_LE(tau / m.self_heating_tau_s, 4.0 + 1e-12);
      EXPECT_NE(tau, m.self_heating_tau_s);
    }
    EXPECT_GE(m.case_tau_s, 1200.0);
    EXPECT_LE(m.case_tau_s, 2400.0);
    EXPECT_LE(std::abs(m.warmup_curvature), 0.3);
  }
  EXPECT_EQ(shipped.drawn_unit(3).warmup_tau_s, shipped.drawn_unit(3).warmup_tau_s);
  EXPECT_NE(shipped.drawn_unit(3).warmup_tau_s, shipped.drawn_unit(4).warmup_tau_s);
  devices::config::SimulationConfig config;
  config.unit_seed = 3;
  config.inner_off_tau_s = 2500.0;
  const ImuErrorModel set = devices::sim::simulated_imu_model(config);
  EXPECT_EQ(set.warmup_off_tau_s, 2500.0);
  EXPECT_EQ(set.warmup_tau_s, shipped.drawn_unit(3).warmup_tau_s);
  EXPECT_EQ(devices::sim::simulated_imu_model({}).warmup_off_tau_s, shipped.warmup_off_tau_s);
}

}  // namespace
