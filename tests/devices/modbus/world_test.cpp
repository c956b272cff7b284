// The simulated world: axis motion (profiles, servo settling, limits, encoder), the watchdog,
// faults, the chamber air and the mounting convention. Pure maths: time moves by advance().
#include "devices/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "alignment/attitude.hpp"

namespace {

using devices::sim::AxisSetup;
using devices::sim::World;
constexpr double deg = std::numbers::pi / 180.0;
constexpr std::size_t outer = devices::sim::outer_axis;
constexpr std::size_t middle = devices::sim::middle_axis;

// A table like the shipped profile's defaults, axes enabled, 0.001 deg windows.
void set_up_table(World& w) {
  w.set_axis_limits(outer, AxisSetup{true, 0.0, 0.0, 500.0 * deg, 1000.0 * deg});
  w.set_axis_limits(middle, AxisSetup{false, -95.0 * deg, 95.0 * deg, 500.0 * deg, 1000.0 * deg});
  for (std::size_t i = 0; i < 3; ++i) {
    w.set_position_window(i, 0.001 * deg, 0.0);
    w.enable_axis(i, true);
  }
}

TEST(World, PositionMoveFollowsItsTrapezoidAndEndsOnTheTarget) {
  World w;
  set_up_table(w);
  w.command_position(middle, 30.0 * deg, 10.0 * deg, 10.0 * deg);
  // Trapezoid: 1 s up to 10 deg/s (5 deg), 2 s cruise (20 deg), 1 s down (5 deg) = 4 s, then
  // the 5 Hz, zeta 0.7 servo settles into 0.001 deg within ~4/(zeta w) = 0.18 s.
  double max_rate = 0.0;
  for (int k = 0; k < 390; ++k) {
    w.advance(0.01);
    max_rate = std::max(max_rate, std::fabs(w.axis(middle).rate));
  }
  EXPECT_FALSE(w.axis(middle).in_position);  // 3.9 s: still decelerating
  for (int k = 0; k < 60; ++k)
    w.advance(0.01);
  const auto a = w.axis(middle);
  EXPECT_TRUE(a.in_position);  // 4.5 s
  EXPECT_FALSE(a.moving);
  // The servo snaps onto the reference once within 1e-12 rad, so the encoder reads the target
  // rounded to its 2^-24-turn count: within half a count.
  EXPECT_NEAR(a.encoder_rad, 30.0 * deg, 0.5 * 2.0 * std::numbers::pi / 16777216.0 + 1e-15);
  // The reference never exceeds 10 deg/s. The servo lags the accelerating reference by a/w^2;
  // when the acceleration stops, that lag decays with a rate error of at most
  // (a/w)/sqrt(1-zeta^2) * e^(-zeta arccos(zeta)/sqrt(1-zeta^2)) sin(arccos zeta)
  // = (10/31.42)/0.714 * 0.4586 * 0.714 = 0.146 deg/s: the peak is 10.146 deg/s.
  EXPECT_LE(max_rate, 10.16 * deg);
  EXPECT_GT(max_rate, 9.9 * deg);
}

TEST(World, MoveToWhereTheAxisStandsIsInPositionAfterTheWindowTime) {
  World w;
  set_up_table(w);
  w.set_position_window(outer, 0.001 * deg, 1.0);
  w.command_position(outer, 0.0, 10.0 * deg, 10.0 * deg);  // the axis is at 0 already
  w.advance(0.5);
  EXPECT_FALSE(w.axis(outer).in_position);  // not yet in the window for its time
  w.advance(0.6);
  EXPECT_TRUE(w.axis(outer).in_position);
  EXPECT_FALSE(w.axis(outer).moving);
}

TEST(World, ContinuousAxisTakesTheShorterWayRound) {
  World w;
  set_up_table(w);
  w.command_position(outer, 350.0 * deg, 0.0, 0.0);
  w.advance(10.0);
  ASSERT_NEAR(w.axis(outer).angle_rad, 350.0 * deg, 1e-6);
  w.command_position(outer, 10.0 * deg, 20.0 * deg, 100.0 * deg);
  w.advance(0.2);
  EXPECT_GT(w.axis(outer).rate, 0.0);  // 350 -> 10 is +20 deg, not -340
  w.advance(5.0);
  EXPECT_NEAR(w.axis(outer).angle_rad, 10.0 * deg, 1e-6);
}

TEST(World, TargetOutsideTheRangeIsClampedAndFlagsTheLimit) {
  World w;
  set_up_table(w);
  w.command_position(middle, 120.0 * deg, 0.0, 0.0);
  w.advance(5.0);
  const auto a = w.axis(middle);
  EXPECT_TRUE(a.limit);
  EXPECT_NEAR(a.angle_rad, 95.0 * deg, 1e-6);
}

TEST(World, RateModeBrakesToStopAtTheEndOfTravel) {
  World w;
  set_up_table(w);
  w.command_rate(middle, 100.0 * deg, 100.0 * deg);
  w.advance(5.0);
  const auto a = w.axis(middle);
  EXPECT_TRUE(a.limit);
  // Braking ahead of the limit at 100 deg/s^2 stops the reference on 95 deg; the servo's
  // overshoot at the stop is below 0.01 deg (the velocity step response, 4.6 % of a/w^2).
  EXPECT_LE(a.angle_rad, 95.01 * deg);
  EXPECT_GT(a.angle_rad, 94.9 * deg);
  EXPECT_NEAR(a.rate, 0.0, 1e-6);
}

TEST(World, WatchdogStopsTheAxesWhenTheHeartbeatStops) {
  World w;
  set_up_table(w);
  w.set_watchdog_timeout(2.0);
  w.command_rate(outer, 10.0 * deg, 100.0 * deg);
  for (int k = 1; k <= 10; ++k) {
    w.heartbeat(static_cast<std::uint16_t>(k));
    w.advance(0.5);
  }
  EXPECT_FALSE(w.watchdog_expired());
  EXPECT_NEAR(w.axis(outer).rate, 10.0 * deg, 1e-6);
  w.advance(2.5);  // no heartbeat for 2.5 s > 2 s
  EXPECT_TRUE(w.watchdog_expired());
  EXPECT_NEAR(w.axis(outer).rate, 0.0, 1e-6);
  w.heartbeat(11);
  EXPECT_TRUE(w.watchdog_expired());  // latched, as a CiA 402 fault
  w.reset_fault(outer);
  EXPECT_FALSE(w.watchdog_expired());
}

TEST(World, FaultStopsAndDisablesTheAxisUntilReset) {
  World w;
  set_up_table(w);
  w.command_rate(outer, 10.0 * deg, 100.0 * deg);
  w.advance(1.0);
  w.set_axis_fault(outer, true);
  w.advance(1.0);
  auto a = w.axis(outer);
  EXPECT_TRUE(a.fault);
  EXPECT_FALSE(a.enabled);
  EXPECT_NE(a.error_code, 0);
  w.reset_fault(outer);  // the cause is still there
  EXPECT_TRUE(w.axis(outer).fault);
  w.set_axis_fault(outer, false);
  w.reset_fault(outer);
  w.enable_axis(outer, true);
  a = w.axis(outer);
  EXPECT_FALSE(a.fault);
  EXPECT_TRUE(a.enabled);
}

TEST(World, ChamberAirFollowsTheRampWithALagThenOvershootsALittle) {
  World w;
  w.set_chamber_control(40.0, 1.0 / 60.0);  // 20 -> 40 deg C at 1 deg C/min
  w.advance(600.0);
  EXPECT_NEAR(w.working_set_point_c(), 30.0, 1e-9);
  // A second-order system (w = 1/105 s, zeta 0.7) lags a ramp r by 2 zeta r / w
  // = 2 * 0.7 * (1/60) * 105 = 2.45 deg C once the start transient (~ 4/(zeta w) = 10 min)
  // has faded; the 0.5 s Euler steps and the remaining transient leave well under 0.1 deg C.
  EXPECT_NEAR(w.air_temp_c(), 30.0 - 2.45, 0.1);
  double peak = 0.0;
  for (int k = 0; k < 7200; ++k) {
    w.advance(1.0);
    peak = std::max(peak, w.air_temp_c());
  }
  // At the end of the ramp the lag decays as e^(-zeta w t)(A cos + B sin) with A = 2.45 and
  // B = (-r + zeta w A)/w_d: its undershoot of the error is 0.0716 A = 0.176 deg C.
  EXPECT_NEAR(peak - 40.0, 0.176, 0.02);
  EXPECT_NEAR(w.air_temp_c(), 40.0, 0.01);  // two hours later: settled
}

TEST(World, AChamberRegulatesOnItsReadingSoItsOffsetMovesTheTrueAir) {
  devices::sim::WorldConfig config;
  config.air_reading_offset_c = 0.1;  // the controller's sensor reads 0.1 deg C high
  World w(config);
  w.set_chamber_control(30.0, 0.0);
  w.advance(7200.0);
  EXPECT_NEAR(w.air_reading_c(), 30.0, 0.01);
  EXPECT_NEAR(w.air_temp_c(), 29.9, 0.01);
}

TEST(World, ChamberNeverChangesFasterThanItsHeatingAndCoolingCan) {
  World w;
  w.set_chamber_control(-40.0, 0.0);  // a step without a ramp
  double fastest = 0.0;
  double previous = w.air_temp_c();
  for (int k = 0; k < 600; ++k) {
    w.advance(1.0);
    fastest = std::max(fastest, std::fabs(w.air_temp_c() - previous));
    previous = w.air_temp_c();
  }
  EXPECT_LE(fastest, 5.0 / 60.0 + 1e-12);  // the configured 5 deg C/min per second of time
}

TEST(World, MountingConventionGivesTheAttitudeOfTheAxisAngles) {
  World w;
  set_up_table(w);
  w.command_position(outer, 90.0 * deg, 0.0, 0.0);
  w.command_position(middle, 10.0 * deg, 0.0, 0.0);
  w.command_position(devices::sim::inner_axis, -20.0 * deg, 0.0, 0.0);
  w.advance(10.0);
  const alignment::Euler e = alignment::euler_from_dcm(w.c_bn());
  // Heading = outer, pitch = middle, roll = inner; the servo ends exactly on the targets.
  EXPECT_NEAR(e.heading, 90.0 * deg, 1e-9);
  EXPECT_NEAR(e.pitch, 10.0 * deg, 1e-9);
  EXPECT_NEAR(e.roll, -20.0 * deg, 1e-9);
}

TEST(World, RelayCoilNamedAsImuPowerPowersTheImu) {
  devices::sim::WorldConfig config;
  config.imu_power_output = 2;
  World w(config);
  EXPECT_FALSE(w.imu_powered());
  w.set_coil(1, true);
  EXPECT_FALSE(w.imu_powered());
  w.set_coil(2, true);
  EXPECT_TRUE(w.imu_powered());
  EXPECT_THROW(w.set_coil(8, true), std::out_of_range);
}

}  // namespace
