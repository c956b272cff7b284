// The chamber driver (Watlow F4 and F4T profiles) and the power switch against their
// simulators, through Modbus TCP on loopback and RTU through a socat pty pair.
#include <cmath>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/limits.hpp"
#include "devices/modbus/error.hpp"
#include "devices/modbus/modbus_chamber.hpp"
#include "devices/modbus/modbus_power_switch.hpp"
#include "devices/sim/modbus_chamber_model.hpp"
#include "devices/sim/modbus_relay_model.hpp"
#include "devices/sim/modbus_server.hpp"
#include "devices/sim/world.hpp"
#include "tests/devices/modbus/sim_fixture.hpp"

namespace {

using devices::DeviceError;
using devices::Lifecycle;
using devices::LimitError;
using devices::modbus::Errc;
using devices::modbus::ModbusError;
using devices::sim::Fault;
using devices::sim::FaultKind;
using namespace std::chrono_literals;
using testing::HasSubstr;

enum class Link { tcp, rtu };

/// Every fault kind, and the error a driver must report for it on `link`.
struct ExpectedFault {
  Fault fault;
  Errc tcp;
  Errc rtu;
};
const std::vector<ExpectedFault>& every_fault() {
  static const std::vector<ExpectedFault> faults{
      {Fault{FaultKind::silent}, Errc::timeout, Errc::timeout},
      // 150 ms: beyond fault_options()' 100 ms timeout, inside the RTU drain of another 100 ms.
      {Fault{FaultKind::late, 150ms}, Errc::timeout, Errc::timeout},
      {Fault{FaultKind::exception, 0ms, 4}, Errc::server_failure, Errc::server_failure},
      // RTU has no connection to drop: the simulator goes silent instead.
      {Fault{FaultKind::drop}, Errc::connection_lost, Errc::timeout},
      {Fault{FaultKind::corrupt}, Errc::bad_data, Errc::bad_crc}};
  return faults;
}

/// Starts a simulator for `map` on TCP or on one end of a socat pair, and gives the driver's
/// endpoint.
class Bench {
 public:
  Bench(Link link, const devices::modbus::RegisterMap& map,
        std::unique_ptr<devices::sim::DeviceModel> model, devices::sim::World& world,
        devices::Clock& clock) {
    devices::modbus::Endpoint server_end = devices::modbus::parse_endpoint("tcp://127.0.0.1:0");
    if (link == Link::rtu) {
      pty = std::make_unique<modbus_test::SocatPair>();
      server_end = devices::modbus::parse_endpoint("rtu://" + pty->server_end() + "?baud=19200");
    }
    server = std::make_unique<devices::sim::ModbusServer>(map.kind, map, std::move(model),
                                                          server_end, world, clock);
    client_end = link == Link::rtu
                     ? devices::modbus::parse_endpoint("rtu://" + pty->client_end() + "?baud=19200")
                     : server->endpoint();
  }
  std::unique_ptr<modbus_test::SocatPair> pty;
  std::unique_ptr<devices::sim::ModbusServer> server;
  devices::modbus::Endpoint client_end;
};

// --- chamber -------------------------------------------------------------------------------

class ChamberDriver : public testing::TestWithParam<std::tuple<std::string, Link>> {
 protected:
  void SetUp() override {
    if (std::get<1>(GetParam()) == Link::rtu && !modbus_test::SocatPair::available()) {
      GTEST_SKIP() << "socat is not installed (scripts/setup installs it)";
    }
    map_ = modbus_test::shipped_profile(std::get<0>(GetParam()));
    bench_ = std::make_unique<Bench>(std::get<1>(GetParam()), map_,
                                     std::make_unique<devices::sim::ChamberModel>(map_, world_),
                                     world_, clock_);
    make_driver(modbus_test::test_options());
  }
  void make_driver(devices::modbus::DriverOptions options) {
    options.poll_interval = 1s;  // as configs/bench.sim.yaml: a chamber changes in minutes
    driver_ = std::make_unique<devices::modbus::ModbusChamber>(
        "chamber", map_, bench_->client_end, options, modbus_test::test_chamber_limits(), clock_);
  }
  devices::sim::ModbusServer& server() { return *bench_->server; }
  bool is_f4() const { return std::get<0>(GetParam()) == "chamber-watlow-f4"; }

  devices::VirtualClock clock_;
  devices::sim::World world_;
  devices::modbus::RegisterMap map_;
  std::unique_ptr<Bench> bench_;
  std::unique_ptr<devices::modbus::ModbusChamber> driver_;
};

TEST_P(ChamberDriver, SettlesInItsBandAfterASetPoint) {
  driver_->connect();
  driver_->activate();
  EXPECT_DOUBLE_EQ(driver_->controller_ramp_c_per_min(), 1.0);  // the profiles' default
  const auto start = clock_.now();
  ASSERT_FALSE(driver_->set_point(30.0).wait(3h));
  // 10 deg C at the controller's 1 deg C/min take 10 min, then the lag of 2.45 deg C fades
  // and the air must stay in the band for the 5 min stable time: at least 15 min in all.
  EXPECT_GE(clock_.now() - start, 15min);
  const devices::ChamberState s = driver_->read();
  EXPECT_NEAR(s.air_temp_c, 30.0, 0.2);  // the configured band
  EXPECT_DOUBLE_EQ(s.set_point_c, 30.0);
  EXPECT_DOUBLE_EQ(s.working_set_point_c, 30.0);
  // The F4 shows tenths (decimals 1): the reading is the air within 0.05 deg C; the F4T's
  // float32 keeps 7 digits: within 1e-5 deg C.
  EXPECT_NEAR(s.air_temp_c, world_.air_temp_c(), is_f4() ? 0.05 : 1e-5);
}

TEST_P(ChamberDriver, SetPointOutsideTheRangeIsRefusedBeforeAnythingIsSent) {
  driver_->connect();
  driver_->activate();
  const std::uint64_t writes = server().writes_seen();
  try {
    driver_->set_point(80.0);
    ADD_FAILURE() << "80 deg C accepted";
  } catch (const LimitError& e) {
    EXPECT_THAT(e.what(), HasSubstr("chamber: set point 80 deg C is outside [-45, 65] deg C"));
  }
  EXPECT_THROW(driver_->set_point(-50.0), LimitError);
  EXPECT_EQ(server().writes_seen(), writes);
  EXPECT_DOUBLE_EQ(world_.chamber_set_point_c(), 20.0);
}

TEST_P(ChamberDriver, ControllerRampFasterThanTheLimitIsRefused) {
  server().set_value("ramp_rate", 5.0);  // 5 deg C/min set at the front panel
  driver_->connect();
  const std::uint64_t writes = server().writes_seen();
  try {
    driver_->activate();
    ADD_FAILURE() << "a 5 deg C/min ramp was accepted";
  } catch (const LimitError& e) {
    EXPECT_THAT(e.what(), HasSubstr("ramps at 5 deg C/min, faster than "
                                    "limits.chamber.max_ramp_c_per_min 2"));
  }
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::connected);
  server().set_value("ramp_action", static_cast<double>(*map_.at("ramp_action").value_of("off")));
  EXPECT_THROW(driver_->activate(), LimitError);  // no ramp at all is faster still
  EXPECT_EQ(server().writes_seen(), writes);
}

TEST_P(ChamberDriver, RampPerHourIsConvertedBeforeTheCheck) {
  server().set_value("ramp_scale",
                     static_cast<double>(*map_.at("ramp_scale").value_of("per_hour")));
  server().set_value("ramp_rate", 60.0);  // 60 deg C/h = 1 deg C/min
  driver_->connect();
  driver_->activate();
  EXPECT_DOUBLE_EQ(driver_->controller_ramp_c_per_min(), 1.0);
}

TEST_P(ChamberDriver, ControllerInFahrenheitIsRefused) {
  server().set_value("units", static_cast<double>(*map_.at("units").value_of("fahrenheit")));
  driver_->connect();
  try {
    driver_->activate();
    ADD_FAILURE() << "deg F accepted";
  } catch (const DeviceError& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not show deg C"));
  }
}

TEST_P(ChamberDriver, ExceptionNamesTheRegisterAndRecovers) {
  driver_->connect();
  driver_->activate();
  server().inject(Fault{FaultKind::exception, 0ms, 2});
  try {
    driver_->read();
    ADD_FAILURE() << "no exception";
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.code(), Errc::illegal_data_address);
    EXPECT_THAT(e.what(), HasSubstr("chamber: reading "));
    EXPECT_THAT(e.what(), HasSubstr("(holding register"));
    EXPECT_THAT(e.what(), HasSubstr("Modbus exception 02 (illegal data address)"));
  }
  EXPECT_EQ(driver_->lifecycle(), Lifecycle::fault);
  server().clear_fault();
  driver_->connect();
  driver_->activate();
  // The air starts at 20 deg C; the F4's tenths (and the F4T's float) read it within 0.05.
  EXPECT_NEAR(driver_->read().air_temp_c, 20.0, 0.05);
}

TEST_P(ChamberDriver, SilentControllerTimesOutThenRecovers) {
  make_driver(modbus_test::fault_options());
  driver_->connect();
  driver_->activate();
  server().inject(Fault{FaultKind::silent});
  try {
    driver_->read();
    ADD_FAILURE() << "a silent controller answered";
  } catch (const DeviceError& e) {
    EXPECT_EQ(e.code(), Errc::timeout);
  }
  server().clear_fault();
  driver_->connect();
  driver_->activate();
  EXPECT_NO_THROW(driver_->read());
}

TEST_P(ChamberDriver, EveryInjectedFaultIsTypedAndTheDriverRecovers) {
  make_driver(modbus_test::fault_options());
  driver_->connect();
  driver_->activate();
  const Link link = std::get<1>(GetParam());
  for (const ExpectedFault& e : every_fault()) {
    server().inject(e.fault);
    try {
      driver_->read();
      ADD_FAILURE() << "fault " << static_cast<int>(e.fault.kind) << " went unnoticed";
    } catch (const DeviceError& error) {
      EXPECT_EQ(error.code(), link == Link::tcp ? e.tcp : e.rtu)
          << "fault " << static_cast<int>(e.fault.kind) << ": " << error.what();
    }
    EXPECT_EQ(driver_->lifecycle(), Lifecycle::fault);
    server().clear_fault();
    driver_->connect();
    driver_->activate();
    EXPECT_NO_THROW(driver_->read()) << "fault " << static_cast<int>(e.fault.kind);
  }
}

TEST_P(ChamberDriver, SafeStopSendsTheSafeSetPoint) {
  driver_->connect();
  driver_->activate();
  auto status = driver_->set_point(40.0);
  EXPECT_FALSE(status.done());
  driver_->safe_stop();
  EXPECT_DOUBLE_EQ(world_.chamber_set_point_c(), 20.0);  // limits.chamber.safe_set_point_c
}

INSTANTIATE_TEST_SUITE_P(Profiles, ChamberDriver,
                         testing::Combine(testing::Values("chamber-watlow-f4",
                                                          "chamber-watlow-f4t"),
                                          testing::Values(Link::tcp, Link::rtu)),
                         [](const testing::TestParamInfo<std::tuple<std::string, Link>>& p) {
                           const std::string profile =
                               std::get<0>(p.param) == "chamber-watlow-f4" ? "F4" : "F4T";
                           return profile + (std::get<1>(p.param) == Link::tcp ? "Tcp" : "Rtu");
                         });

// The F4's decimal point setting scales its 16-bit temperatures.
TEST(ChamberDriverF4, DecimalsRegisterScalesTemperatures) {
  devices::VirtualClock clock;
  devices::sim::World world;
  const auto map = modbus_test::shipped_profile("chamber-watlow-f4");
  Bench bench(Link::tcp, map, std::make_unique<devices::sim::ChamberModel>(map, world), world,
              clock);
  bench.server->set_value("decimals", 2.0);
  bench.server->set_value("set_point", 20.0);  // re-entered in hundredths
  devices::modbus::ModbusChamber driver("chamber", map, bench.client_end,
                                        modbus_test::test_options(),
                                        modbus_test::test_chamber_limits(), clock);
  driver.connect();
  driver.activate();
  ASSERT_FALSE(driver.set_point(21.37).wait(3h));
  const auto s = driver.read();
  EXPECT_DOUBLE_EQ(s.set_point_c, 21.37);  // exact in hundredths
  EXPECT_NEAR(world.chamber_set_point_c(), 21.37, 1e-12);
  EXPECT_NEAR(s.air_temp_c, world.air_temp_c(), 0.005);  // half a hundredth
}

// A decimal point setting no 16-bit temperature can have (here 0xC80A, which made every reading
// 0 deg C, since 10^51210 is infinite) refuses the chamber instead of scaling by it.
TEST(ChamberDriverF4, RefusesADecimalsSettingOutOfRange) {
  devices::VirtualClock clock;
  devices::sim::World world;
  const auto map = modbus_test::shipped_profile("chamber-watlow-f4");
  Bench bench(Link::tcp, map, std::make_unique<devices::sim::ChamberModel>(map, world), world,
              clock);
  bench.server->set_value("decimals", 51210.0);
  devices::modbus::ModbusChamber driver("chamber", map, bench.client_end,
                                        modbus_test::test_options(),
                                        modbus_test::test_chamber_limits(), clock);
  try {
    driver.connect();
    ADD_FAILURE() << "connected with decimals 51210";
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.code(), Errc::value_out_of_range);
    EXPECT_THAT(e.what(), HasSubstr("decimals (holding register 606)"));
  }
  EXPECT_EQ(driver.lifecycle(), Lifecycle::fault);
}

// --- power switch --------------------------------------------------------------------------

class PowerSwitchDriver : public testing::TestWithParam<Link> {
 protected:
  void SetUp() override {
    if (GetParam() == Link::rtu && !modbus_test::SocatPair::available()) {
      GTEST_SKIP() << "socat is not installed (scripts/setup installs it)";
    }
    map_ = modbus_test::shipped_profile("power-relay");
    bench_ = std::make_unique<Bench>(
        GetParam(), map_, std::make_unique<devices::sim::RelayModel>(map_, world_), world_, clock_);
  }
  std::unique_ptr<devices::modbus::ModbusPowerSwitch> make(
      devices::modbus::SafeState safe,
      const devices::modbus::DriverOptions& options = modbus_test::test_options()) {
    return std::make_unique<devices::modbus::ModbusPowerSwitch>(
        "power", map_, bench_->client_end, options, "output_1", "feedback_1", safe, clock_);
  }

  devices::VirtualClock clock_;
  devices::sim::World world_;  // imu_power_output 0 = output_1, the first coil
  devices::modbus::RegisterMap map_;
  std::unique_ptr<Bench> bench_;
};

TEST_P(PowerSwitchDriver, SwitchesTheImuPowerAndReadsTheContactBack) {
  auto power = make(devices::modbus::SafeState::keep);
  power->connect();
  power->activate();
  EXPECT_FALSE(world_.imu_powered());
  ASSERT_FALSE(power->set(true).wait(5s));
  EXPECT_TRUE(world_.imu_powered());
  const devices::PowerState s = power->read();
  EXPECT_TRUE(s.commanded_on);
  EXPECT_TRUE(s.feedback_on);
  ASSERT_FALSE(power->set(false).wait(5s));
  EXPECT_FALSE(world_.imu_powered());
  EXPECT_FALSE(world_.coil(1));  // only output_1 moved
}

TEST_P(PowerSwitchDriver, ExceptionNamesTheCoil) {
  auto power = make(devices::modbus::SafeState::keep);
  power->connect();
  power->activate();
  bench_->server->inject(Fault{FaultKind::exception, 0ms, 1});
  try {
    power->set(true);
    ADD_FAILURE() << "no exception";
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.code(), Errc::illegal_function);
    EXPECT_THAT(e.what(), HasSubstr("power: writing output_1 (coil 0): Modbus exception 01"));
  }
  EXPECT_EQ(power->lifecycle(), Lifecycle::fault);
  EXPECT_FALSE(world_.imu_powered());
  bench_->server->clear_fault();
  power->connect();
  power->activate();
  EXPECT_FALSE(power->set(true).wait(5s));
}

TEST_P(PowerSwitchDriver, EveryInjectedFaultIsTypedAndTheDriverRecovers) {
  auto power = make(devices::modbus::SafeState::keep, modbus_test::fault_options());
  power->connect();
  power->activate();
  for (const ExpectedFault& e : every_fault()) {
    bench_->server->inject(e.fault);
    try {
      power->read();
      ADD_FAILURE() << "fault " << static_cast<int>(e.fault.kind) << " went unnoticed";
    } catch (const DeviceError& error) {
      EXPECT_EQ(error.code(), GetParam() == Link::tcp ? e.tcp : e.rtu)
          << "fault " << static_cast<int>(e.fault.kind) << ": " << error.what();
    }
    bench_->server->clear_fault();
    power->connect();
    power->activate();
    EXPECT_FALSE(power->set(true).wait(5s)) << "fault " << static_cast<int>(e.fault.kind);
  }
}

TEST_P(PowerSwitchDriver, SafeStopKeepsOrSwitchesOffAsConfigured) {
  auto keep = make(devices::modbus::SafeState::keep);
  keep->connect();
  keep->activate();
  ASSERT_FALSE(keep->set(true).wait(5s));
  keep->safe_stop();
  EXPECT_TRUE(world_.imu_powered());  // a fault must not spoil a warm start
  keep.reset();
  auto off = make(devices::modbus::SafeState::off);
  off->connect();
  off->activate();
  off->safe_stop();
  EXPECT_FALSE(world_.imu_powered());
}

INSTANTIATE_TEST_SUITE_P(Links, PowerSwitchDriver, testing::Values(Link::tcp, Link::rtu),
                         [](const testing::TestParamInfo<Link>& p) {
                           return p.param == Link::tcp ? "Tcp" : "Rtu";
                         });

}  // namespace
