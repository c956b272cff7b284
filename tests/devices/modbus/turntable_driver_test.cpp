// The turntable driver against its simulator through real sockets: Modbus TCP on loopback and
// RTU through a socat pty pair. Virtual time: a VirtualClock shared by the driver (its
// waits cost nothing) and the simulator (it advances the world to the clock per request).
#include <cmath>
#include <memory>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <modbus.h>

#include "alignment/attitude.hpp"
#include "devices/limits.hpp"
#include "devices/modbus/error.hpp"
#include "devices/modbus/modbus_turntable.hpp"
#include "devices/sim/modbus_server.hpp"
#include "devices/sim/modbus_turntable_model.hpp"
#include "devices/sim/world.hpp"
#include "tests/devices/modbus/sim_fixture.hpp"

namespace {

using devices::Axis;
using devices::DeviceError;
using devices::Lifecycle;
using devices::LimitError;
using devices::StatusErrc;
using devices::modbus::Errc;
using devices::modbus::ModbusError;
using devices::sim::Fault;
using devices::sim::FaultKind;
using modbus_test::deg;
using namespace std::chrono_literals;
using testing::HasSubstr;

enum class Link { tcp, rtu };

// The bench's in-position tolerance (0.001 deg, 10 counts of the profile's 1e-4 deg): a move's
// Status completes only inside it, so every reading after completion is inside it too.
constexpr double tolerance = 0.001 * deg;
// How far the true angle may be from the reported one: the encoder's count (2^-24 turn,
// 2.15e-5 deg) plus the profile's rounding to 1e-4 deg (half a count, 0.5e-4 deg).
constexpr double reading_error = (360.0 / 16777216.0 + 0.5e-4) * deg;

class TurntableDriver : public testing::TestWithParam<Link> {
 protected:
  void SetUp() override {
    if (GetParam() == Link::rtu && !modbus_test::SocatPair::available()) {
      GTEST_SKIP() << "socat is not installed (scripts/setup installs it)";
    }
    map_ = modbus_test::shipped_profile("turntable-3axis");
    devices::modbus::Endpoint server_end = devices::modbus::parse_endpoint("tcp://127.0.0.1:0");
    if (GetParam() == Link::rtu) {
      pty_ = std::make_unique<modbus_test::SocatPair>();
      server_end = devices::modbus::parse_endpoint("rtu://" + pty_->server_end() + "?baud=115200");
    }
    server_ = std::make_unique<devices::sim::ModbusServer>(
        "turntable", map_, std::make_unique<devices::sim::TurntableModel>(map_, world_), server_end,
        world_, clock_);
    driver_ = make_driver(modbus_test::test_turntable_limits(), modbus_test::test_options());
  }

  /// A driver with the fault tests' short timeouts (sim_fixture.hpp).
  void use_fault_options() {
    driver_ = make_driver(modbus_test::test_turntable_limits(), modbus_test::fault_options());
  }

  std::unique_ptr<devices::modbus::ModbusTurntable> make_driver(
      const devices::TurntableLimits& l, const devices::modbus::DriverOptions& options) {
    const devices::modbus::Endpoint client_end =
        GetParam() == Link::rtu
            ? devices::modbus::parse_endpoint("rtu://" + pty_->client_end() + "?baud=115200")
            : server_->endpoint();
    return std::make_unique<devices::modbus::ModbusTurntable>("turntable", map_, client_end,
                                                              options, l, clock_);
  }

  void activate() {
    driver_->connect();
    driver_->activate();
    ASSERT_EQ(driver_->lifecycle(), Lifecycle::active);
  }

  /// Moves and waits; 120 s of virtual time is beyond any move of these tests (the longest,
  /// 180 deg at 20 deg/s, takes 11 s).
  void move_and_check(Axis axis, double angle) {
    auto status = driver_->move_to(axis, angle);
    ASSERT_FALSE(status.wait(120s)) << to_string(axis) << " to " << angle / deg << " deg";
    const devices::TurntableState s = driver_->read();
    const auto i = static_cast<std::size_t>(axis);
    EXPECT_NEAR(s.axes[i].angle_rad, angle, tolerance) << to_string(axis);
    EXPECT_TRUE(s.axes[i].in_position) << to_string(axis);
    EXPECT_FALSE(s.axes[i].fault);
    const auto truth = world_.axis(i);
    EXPECT_NEAR(truth.angle_rad, angle, tolerance + reading_error) << to_string(axis);
  }

  devices::VirtualClock clock_;
  devices::sim::World world_;
  devices::modbus::RegisterMap map_;
  std::unique_ptr<modbus_test::SocatPair> pty_;
  std::unique_ptr<devices::sim::ModbusServer> server_;
  std::unique_ptr<devices::modbus::ModbusTurntable> driver_;
};

TEST_P(TurntableDriver, ReachesEachCommandedAngleWithinToleranceAndReportsInPosition) {
  activate();
  move_and_check(Axis::outer, 90.0 * deg);
  move_and_check(Axis::outer, 270.0 * deg);  // the shorter way round: -180 deg
  move_and_check(Axis::outer, 0.0);
  move_and_check(Axis::middle, 30.0 * deg);
  move_and_check(Axis::middle, -45.0 * deg);
  move_and_check(Axis::inner, 120.0 * deg);
  move_and_check(Axis::inner, -170.0 * deg);
}

TEST_P(TurntableDriver, MovesAllThreeAxesToAnAttitude) {
  activate();
  auto status = driver_->move_to({90.0 * deg, 10.0 * deg, -20.0 * deg});
  ASSERT_FALSE(status.wait(120s));
  const alignment::Euler e = alignment::euler_from_dcm(world_.c_bn());
  // Each true angle is within the tolerance plus the reading error of its target.
  EXPECT_NEAR(e.heading, 90.0 * deg, tolerance + reading_error);
  EXPECT_NEAR(e.pitch, 10.0 * deg, tolerance + reading_error);
  EXPECT_NEAR(e.roll, -20.0 * deg, tolerance + reading_error);
}

TEST_P(TurntableDriver, SettlingTakesAtLeastTheSettleTime) {
  activate();
  const auto start = clock_.now();
  ASSERT_FALSE(driver_->move_to(Axis::middle, 10.0 * deg).wait(60s));
  // 10 deg at 10 deg/s and 10 deg/s^2: 2 s of triangle profile (1 s up, 1 s down), then the
  // 1 s settle time: never done before 3 s.
  EXPECT_GE(clock_.now() - start, 3s);
}

TEST_P(TurntableDriver, RateModeReachesTheRateAndStopRestsTheAxis) {
  activate();
  ASSERT_FALSE(driver_->run_rate(Axis::outer, 15.0 * deg).wait(60s));
  // The Status allows 1 % + 1e-4 rad/s; the simulated servo holds the rate exactly.
  EXPECT_NEAR(driver_->read().axes[0].rate, 15.0 * deg, 0.01 * 15.0 * deg + 1e-4);
  EXPECT_EQ(driver_->read().axes[0].mode, devices::AxisState::Mode::rate);
  ASSERT_FALSE(driver_->stop(Axis::outer).wait(60s));
  const auto s = driver_->read();
  EXPECT_FALSE(s.axes[0].moving);
  EXPECT_NEAR(world_.axis(0).rate, 0.0, 1e-6);  // "moving" ends below 1e-6 rad/s
}

TEST_P(TurntableDriver, LimitsRefuseBadCommandsBeforeAnythingIsSent) {
  activate();
  const std::uint64_t writes = server_->writes_seen();
  const std::uint64_t requests = server_->requests_seen();
  EXPECT_THROW(driver_->move_to(Axis::middle, 95.0 * deg), LimitError);
  EXPECT_THROW(driver_->move_to(Axis::inner, -181.0 * deg), LimitError);
  EXPECT_THROW(driver_->run_rate(Axis::outer, 25.0 * deg), LimitError);  // max 20 deg/s
  EXPECT_THROW(driver_->run_rate(Axis::middle, 1.0 * deg), LimitError);  // not continuous
  EXPECT_THROW(driver_->move_to(Axis::middle, std::nan("")), LimitError);
  // One bad angle refuses the whole three-axis move: the good ones are not sent either.
  EXPECT_THROW(driver_->move_to({10.0 * deg, 0.0, 200.0 * deg}), LimitError);
  EXPECT_EQ(server_->writes_seen(), writes);
  EXPECT_EQ(server_->requests_seen(), requests);
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::active);
  try {
    driver_->move_to(Axis::middle, 95.0 * deg);
  } catch (const LimitError& e) {
    EXPECT_THAT(e.what(), HasSubstr("middle angle 95 deg is outside [-90, 90] deg"));
    EXPECT_THAT(e.what(), HasSubstr("limits.turntable.middle"));
  }
}

TEST_P(TurntableDriver, ActivateRefusesLimitsWiderThanTheControllers) {
  server_->set_value("middle.max_position", 80.0 * deg);  // the lab narrowed the controller
  driver_->connect();
  const std::uint64_t writes = server_->writes_seen();
  try {
    driver_->activate();
    ADD_FAILURE() << "activate() accepted limits beyond the controller's";
  } catch (const LimitError& e) {
    EXPECT_THAT(e.what(), HasSubstr("limits.turntable.middle [-90, 90] deg is wider than the "
                                    "controller's [-95, 80] deg"));
  }
  EXPECT_EQ(server_->writes_seen(), writes);
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::connected);
}

TEST_P(TurntableDriver, SilentDeviceTimesOutThenRecovers) {
  use_fault_options();
  activate();
  server_->inject(Fault{FaultKind::silent});
  try {
    driver_->read();
    ADD_FAILURE() << "a silent device answered";
  } catch (const DeviceError& e) {
    EXPECT_EQ(e.code(), Errc::timeout);
    EXPECT_THAT(e.what(), HasSubstr("turntable: reading system_status..inner.error_code"));
  }
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::fault);
  server_->clear_fault();
  driver_->connect();
  driver_->activate();
  move_and_check(Axis::middle, 5.0 * deg);
}

TEST_P(TurntableDriver, LateAnswerWithinTheTimeoutIsFineBeyondItTimesOut) {
  use_fault_options();
  activate();
  // 30 ms is under the 100 ms response timeout: answered.
  server_->inject(Fault{FaultKind::late, 30ms});
  EXPECT_NO_THROW(driver_->read());
  // 150 ms is beyond it (and inside the 100 ms an RTU driver waits to drain a late frame).
  server_->inject(Fault{FaultKind::late, 150ms});
  try {
    driver_->read();
    ADD_FAILURE() << "a late answer was accepted";
  } catch (const DeviceError& e) {
    EXPECT_EQ(e.code(), Errc::timeout);
  }
  server_->clear_fault();
  driver_->connect();
  driver_->activate();
  move_and_check(Axis::inner, -5.0 * deg);
}

TEST_P(TurntableDriver, ExceptionNamesTheDeviceTheRegisterAndTheException) {
  use_fault_options();
  activate();
  server_->inject(Fault{FaultKind::exception, 0ms, 4});
  try {
    driver_->read();
    ADD_FAILURE() << "no exception";
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.code(), Errc::server_failure);
    EXPECT_EQ(e.device(), "turntable");
    EXPECT_THAT(e.what(),
                HasSubstr("turntable: reading system_status..inner.error_code (input "
                          "registers 0-21): Modbus exception 04 (server device failure)"));
  }
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::fault);
  server_->clear_fault();
  driver_->connect();
  driver_->activate();
  move_and_check(Axis::outer, 45.0 * deg);
}

TEST_P(TurntableDriver, OneCorruptReplyIsRetriedAPersistentOneIsAnError) {
  use_fault_options();
  activate();
  server_->inject(Fault{FaultKind::corrupt, 0ms, 4, 1});
  EXPECT_NO_THROW(driver_->read());  // the retry gets a good reply
  server_->inject(Fault{FaultKind::corrupt});
  try {
    driver_->read();
    ADD_FAILURE() << "a corrupt reply was accepted";
  } catch (const DeviceError& e) {
    // TCP: wrong transaction id; RTU: bad CRC.
    EXPECT_EQ(e.code(), GetParam() == Link::tcp ? Errc::bad_data : Errc::bad_crc);
  }
  server_->clear_fault();
  driver_->connect();
  driver_->activate();
  move_and_check(Axis::middle, -5.0 * deg);
}

TEST_P(TurntableDriver, DroppedConnectionIsReconnectedOrReported) {
  use_fault_options();
  activate();
  if (GetParam() == Link::tcp) {
    const std::uint64_t connections = driver_->transport().connections();
    server_->inject(Fault{FaultKind::drop, 0ms, 4, 1});
    EXPECT_NO_THROW(driver_->read());  // reconnects and repeats the request
    EXPECT_EQ(driver_->transport().connections(), connections + 1);
  }
  server_->inject(Fault{FaultKind::drop});
  try {
    driver_->read();
    ADD_FAILURE() << "a dropping device answered";
  } catch (const DeviceError& e) {
    // TCP: the server closes the connection; RTU has no connection, so it goes silent.
    EXPECT_EQ(e.code(), GetParam() == Link::tcp ? Errc::connection_lost : Errc::timeout);
  }
  server_->clear_fault();
  driver_->connect();
  driver_->activate();
  move_and_check(Axis::outer, 10.0 * deg);
}

TEST_P(TurntableDriver, AxisFaultFailsTheMoveAndSafeStopsTheTable) {
  activate();
  ASSERT_FALSE(driver_->run_rate(Axis::outer, 10.0 * deg).wait(60s));
  auto move = driver_->move_to(Axis::middle, 60.0 * deg);
  clock_.sleep_for(1s);
  world_.set_axis_fault(1, true);
  EXPECT_EQ(move.wait(60s), StatusErrc::device_fault);
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::fault);
  const auto s = driver_->read();
  EXPECT_TRUE(s.axes[1].fault);
  EXPECT_EQ(s.axes[1].error_code, 0xFF01);
  clock_.sleep_for(5s);  // 10 deg/s stops in 1 s at the 10 deg/s^2 of the limits
  EXPECT_FALSE(driver_->read().axes[0].moving);  // a request: the simulator catches up
  // safe_stop() stopped the outer axis too ("moving" ends below 1e-6 rad/s).
  EXPECT_NEAR(world_.axis(0).rate, 0.0, 1e-6);
  world_.set_axis_fault(1, false);  // the cause is gone
  driver_->connect();
  driver_->activate();  // resets the fault
  move_and_check(Axis::middle, 20.0 * deg);
}

TEST_P(TurntableDriver, WatchdogStopsTheTableWhenTheBenchFallsSilent) {
  activate();
  ASSERT_FALSE(driver_->run_rate(Axis::outer, 10.0 * deg).wait(60s));
  clock_.sleep_for(3s);  // no request for 3 s > the 2 s watchdog
  const auto s = driver_->read();
  EXPECT_TRUE(s.watchdog_expired);
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::fault);
  // The watchdog stopped it: 10 deg/s at the controller's 1000 deg/s^2 stops in 10 ms, far
  // inside the 3 s; "moving" ends below 1e-6 rad/s.
  EXPECT_NEAR(world_.axis(0).rate, 0.0, 1e-6);
}

TEST_P(TurntableDriver, DeactivateStopsAndDisablesTheAxes) {
  activate();
  ASSERT_FALSE(driver_->run_rate(Axis::outer, 10.0 * deg).wait(60s));
  driver_->deactivate();
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::connected);
  clock_.sleep_for(5s);
  EXPECT_FALSE(driver_->read().axes[0].enabled);
  EXPECT_THROW(driver_->move_to(Axis::outer, 0.0), DeviceError);  // not active
}

INSTANTIATE_TEST_SUITE_P(Links, TurntableDriver, testing::Values(Link::tcp, Link::rtu),
                         [](const testing::TestParamInfo<Link>& p) {
                           return p.param == Link::tcp ? "Tcp" : "Rtu";
                         });

// --- TCP only: several clients, the control block ------------------------------------------

class TurntableServer : public testing::Test {
 protected:
  TurntableServer()
      : map_(modbus_test::shipped_profile("turntable-3axis")),
        server_("turntable", map_, std::make_unique<devices::sim::TurntableModel>(map_, world_),
                devices::modbus::parse_endpoint("tcp://127.0.0.1:0"), world_, clock_) {}

  /// A raw libmodbus client, not the project's driver.
  modbus_t* raw_client() {
    modbus_t* c = modbus_new_tcp("127.0.0.1", server_.endpoint().port);
    EXPECT_EQ(modbus_connect(c), 0);
    return c;
  }

  devices::VirtualClock clock_;
  devices::sim::World world_;
  devices::modbus::RegisterMap map_;
  devices::sim::ModbusServer server_;
};

TEST_F(TurntableServer, ServesSeveralClientsAtOnce) {
  devices::modbus::ModbusTurntable commander("turntable", map_, server_.endpoint(),
                                             modbus_test::test_options(),
                                             modbus_test::test_turntable_limits(), clock_);
  devices::modbus::ModbusTurntable watcher("turntable", map_, server_.endpoint(),
                                           modbus_test::test_options(),
                                           modbus_test::test_turntable_limits(), clock_);
  commander.connect();
  commander.activate();
  watcher.connect();  // reads only
  auto status = commander.move_to(Axis::outer, 30.0 * deg);
  ASSERT_FALSE(status.wait(60s));
  EXPECT_NEAR(watcher.read().axes[0].angle_rad, 30.0 * deg, tolerance);
  modbus_t* third = raw_client();
  std::uint16_t words[22] = {};
  EXPECT_EQ(modbus_read_input_registers(third, 0, 22, words), 22);
  modbus_close(third);
  modbus_free(third);
}

TEST_F(TurntableServer, RequestsOutsideTheProfileGetIllegalAddress) {
  modbus_t* c = raw_client();
  std::uint16_t words[30] = {};
  EXPECT_EQ(modbus_read_input_registers(c, 0, 22, words), 22);
  EXPECT_EQ(modbus_read_input_registers(c, 0, 23, words), -1);  // 22 is not in the map
  EXPECT_EQ(errno, EMBXILADD);
  EXPECT_EQ(modbus_read_registers(c, 38, 2, words), -1);  // the gap between blocks
  EXPECT_EQ(errno, EMBXILADD);
  EXPECT_EQ(modbus_read_registers(c, 5, 1, words), -1);  // half of outer.target_position
  EXPECT_EQ(errno, EMBXILADD);
  const std::uint64_t writes = server_.writes_seen();
  EXPECT_EQ(modbus_write_register(c, 1, 100), 1);  // watchdog_timeout is rw
  EXPECT_EQ(server_.writes_seen(), writes + 1);
  modbus_close(c);
  modbus_free(c);
}

TEST_F(TurntableServer, ControlBlockInjectsAndClearsFaultsForAnyClient) {
  devices::modbus::ModbusTurntable driver("turntable", map_, server_.endpoint(),
                                          modbus_test::test_options(),
                                          modbus_test::test_turntable_limits(), clock_);
  driver.connect();
  driver.activate();
  modbus_t* c = raw_client();
  // Fault kind 3 (exception), parameter 6 (server busy), for every request.
  const std::uint16_t exception_busy[3] = {3, 6, 0};
  ASSERT_EQ(modbus_write_registers(c, devices::sim::control::fault_kind, 3, exception_busy), 3);
  try {
    driver.read();
    ADD_FAILURE() << "no exception";
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.code(), Errc::server_busy);  // retried once, still busy
  }
  // The control block itself is never faulted: the fault can always be cleared.
  ASSERT_EQ(modbus_write_register(c, devices::sim::control::fault_kind, 0), 1);
  // Bit 1 of the axis-fault word faults the middle axis.
  ASSERT_EQ(modbus_write_register(c, devices::sim::control::axis_faults, 2), 1);
  driver.connect();
  EXPECT_TRUE(driver.read().axes[1].fault);
  std::uint16_t counters[2] = {};
  ASSERT_EQ(modbus_read_registers(c, devices::sim::control::writes_seen, 2, counters), 2);
  EXPECT_EQ(counters[0], static_cast<std::uint16_t>(server_.writes_seen()));
  ASSERT_EQ(modbus_write_register(c, devices::sim::control::axis_faults, 0), 1);
  driver.activate();
  EXPECT_FALSE(driver.read().axes[1].fault);
  modbus_close(c);
  modbus_free(c);
}

}  // namespace
