// A Modbus client that is not ours (Debian's mbpoll) reads the shipped profiles' registers raw
// from the simulators, over TCP and over RTU through a socat pty pair, without the project's
// maps: the addresses, types and word orders below are the ones the profiles document.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/sim/modbus_chamber_model.hpp"
#include "devices/sim/modbus_relay_model.hpp"
#include "devices/sim/modbus_server.hpp"
#include "devices/sim/modbus_turntable_model.hpp"
#include "devices/sim/world.hpp"
#include "tests/devices/modbus/sim_fixture.hpp"
#include "tests/process.hpp"

namespace {

using modbus_test::deg;
using testing::HasSubstr;

enum class Link { tcp, rtu };

class ThirdPartyClient : public testing::TestWithParam<Link> {
 protected:
  void SetUp() override {
    if (::access(MBPOLL, X_OK) != 0) GTEST_SKIP() << "mbpoll is not installed (scripts/setup)";
    if (GetParam() == Link::rtu && !modbus_test::SocatPair::available()) {
      GTEST_SKIP() << "socat is not installed (scripts/setup installs it)";
    }
  }

  /// Starts the simulator of a shipped profile on TCP or on a fresh pty pair.
  void start(const std::string& profile) {
    map_ = modbus_test::shipped_profile(profile);
    std::unique_ptr<devices::sim::DeviceModel> model;
    if (map_.kind == "turntable") {
      model = std::make_unique<devices::sim::TurntableModel>(map_, world_);
    } else if (map_.kind == "chamber") {
      model = std::make_unique<devices::sim::ChamberModel>(map_, world_);
    } else {
      model = std::make_unique<devices::sim::RelayModel>(map_, world_);
    }
    devices::modbus::Endpoint end = devices::modbus::parse_endpoint("tcp://127.0.0.1:0");
    if (GetParam() == Link::rtu) {
      pty_ = std::make_unique<modbus_test::SocatPair>();
      end = devices::modbus::parse_endpoint("rtu://" + pty_->server_end() + "?baud=19200");
    }
    server_ = std::make_unique<devices::sim::ModbusServer>(map_.kind, map_, std::move(model), end,
                                                           world_, clock_);
  }

  /// Runs mbpoll once (-1) with PDU addressing (-0) and a 1 s timeout against the simulator.
  test_process::RunResult mbpoll(std::vector<std::string> args) {
    std::vector<std::string> argv{MBPOLL, "-a", "1", "-0", "-1", "-o", "1"};
    if (GetParam() == Link::tcp) {
      argv.insert(argv.end(), {"-m", "tcp", "-p", std::to_string(server_->endpoint().port)});
    } else {
      argv.insert(argv.end(), {"-m", "rtu", "-b", "19200", "-P", "none", "-d", "8", "-s", "1"});
    }
    std::vector<std::string> values;
    const auto dashes = std::find(args.begin(), args.end(), "--");
    if (dashes != args.end()) {
      values.assign(dashes, args.end());
      args.erase(dashes, args.end());
    }
    argv.insert(argv.end(), args.begin(), args.end());
    argv.push_back(GetParam() == Link::tcp ? "127.0.0.1" : pty_->client_end());
    argv.insert(argv.end(), values.begin(), values.end());
    return test_process::run(argv);
  }

  /// The "[ADDRESS]: VALUE" lines of mbpoll's output.
  static std::map<int, double> values_of(const test_process::RunResult& r) {
    std::map<int, double> v;
    const std::regex line(R"(\[(\d+)\]:\s+(-?[0-9.eE+-]+))");
    for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), line);
         it != std::sregex_iterator(); ++it) {
      v[std::stoi((*it)[1])] = std::stod((*it)[2]);
    }
    return v;
  }

  devices::ManualClock clock_;  // time stands still: the test moves the world itself
  devices::sim::World world_;
  devices::modbus::RegisterMap map_;
  std::unique_ptr<modbus_test::SocatPair> pty_;
  std::unique_ptr<devices::sim::ModbusServer> server_;
};

TEST_P(ThirdPartyClient, ReadsTheTurntableMapRaw) {
  start("turntable-3axis");
  for (std::size_t i = 0; i < 3; ++i)
    world_.enable_axis(i, true);
  world_.command_position(0, 123.4567 * deg, 0.0, 0.0);
  world_.command_position(1, -30.0 * deg, 0.0, 0.0);
  world_.advance(60.0);  // far beyond both moves at the controller's 500 deg/s
  // outer.actual_position: input 3-4, int32 high word first (-B), 1e-4 deg per count.
  const auto outer = values_of(mbpoll({"-t", "3:int", "-B", "-r", "3", "-c", "1"}));
  ASSERT_EQ(outer.count(3), 1u);
  EXPECT_EQ(outer.at(3), std::llround(world_.axis(0).encoder_rad / deg * 1e4));
  // middle.actual_position: input 10-11, negative.
  const auto middle = values_of(mbpoll({"-t", "3:int", "-B", "-r", "10", "-c", "1"}));
  EXPECT_EQ(middle.at(10), -300000);
  // outer.statusword, input 1: ready (bit 0), switched on (1), enabled (2), target reached
  // (10) = 1 + 2 + 4 + 1024.
  const auto status = values_of(mbpoll({"-t", "3", "-r", "1", "-c", "1"}));
  EXPECT_EQ(status.at(1), 1031);
  // system_status, input 0: interlock closed (bit 0).
  EXPECT_EQ(values_of(mbpoll({"-t", "3", "-r", "0", "-c", "1"})).at(0), 1);
  // An address the profile does not have is refused.
  const auto outside = mbpoll({"-t", "3", "-r", "22", "-c", "1"});
  EXPECT_NE(outside.exit_code, 0);
  EXPECT_THAT(outside.err, HasSubstr("Illegal data address"));
}

TEST_P(ThirdPartyClient, ReadsTheWatlowF4MapRaw) {
  start("chamber-watlow-f4");
  // Register 100 (input 1 value) and 300 (set point 1) hold tenths of deg C (606 = 1).
  const auto v = values_of(mbpoll({"-t", "4", "-r", "100", "-c", "1"}));
  EXPECT_EQ(v.at(100), 200);  // 20.0 deg C
  EXPECT_EQ(values_of(mbpoll({"-t", "4", "-r", "300", "-c", "1"})).at(300), 200);
  EXPECT_EQ(values_of(mbpoll({"-t", "4", "-r", "606", "-c", "1"})).at(606), 1);
  EXPECT_EQ(values_of(mbpoll({"-t", "4", "-r", "901", "-c", "1"})).at(901), 1);  // deg C
  // A third-party write of the set point (25.0 deg C) reaches the controller.
  ASSERT_EQ(mbpoll({"-t", "4", "-r", "300", "--", "250"}).exit_code, 0);
  EXPECT_DOUBLE_EQ(world_.chamber_set_point_c(), 25.0);
}

TEST_P(ThirdPartyClient, ReadsTheWatlowF4TFloatsLowWordFirst) {
  start("chamber-watlow-f4t");
  // mbpoll's float type is low word first unless -B: the F4T's default order.
  EXPECT_EQ(values_of(mbpoll({"-t", "4:float", "-r", "27586", "-c", "1"})).at(27586), 20.0);
  EXPECT_EQ(values_of(mbpoll({"-t", "4:float", "-r", "2782", "-c", "1"})).at(2782), 20.0);
  EXPECT_EQ(values_of(mbpoll({"-t", "4:float", "-r", "2798", "-c", "1"})).at(2798), 1.0);
}

TEST_P(ThirdPartyClient, SwitchesTheRelayAndReadsTheContact) {
  start("power-relay");
  ASSERT_EQ(mbpoll({"-t", "0", "-r", "0", "--", "1"}).exit_code, 0);
  EXPECT_TRUE(world_.imu_powered());  // output_1 is the IMU's supply
  const auto feedback = values_of(mbpoll({"-t", "1", "-r", "0", "-c", "2"}));
  EXPECT_EQ(feedback.at(0), 1);
  EXPECT_EQ(feedback.at(1), 0);
}

TEST_P(ThirdPartyClient, InjectsAndClearsAFaultThroughTheControlBlock) {
  start("chamber-watlow-f4");
  // Holding 65280-65282: fault kind 3 (exception), parameter 4 (server failure), count 0.
  ASSERT_EQ(mbpoll({"-t", "4", "-r", "65280", "--", "3", "4", "0"}).exit_code, 0);
  const auto failed = mbpoll({"-t", "4", "-r", "100", "-c", "1"});
  EXPECT_NE(failed.exit_code, 0);
  EXPECT_THAT(failed.err, HasSubstr("Slave device or server failure"));
  ASSERT_EQ(mbpoll({"-t", "4", "-r", "65280", "--", "0"}).exit_code, 0);
  EXPECT_EQ(values_of(mbpoll({"-t", "4", "-r", "100", "-c", "1"})).at(100), 200);
}

INSTANTIATE_TEST_SUITE_P(Links, ThirdPartyClient, testing::Values(Link::tcp, Link::rtu),
                         [](const testing::TestParamInfo<Link>& p) {
                           return p.param == Link::tcp ? "Tcp" : "Rtu";
                         });

}  // namespace
