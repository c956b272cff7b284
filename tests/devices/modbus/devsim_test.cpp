// `bench devsim`, the built executable: it prints one line per endpoint, serves the shipped
// profiles to the project's drivers at an accelerated time scale, stops on SIGTERM, and
// refuses a bad bench config with one line naming the file, the line and the key.
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "devices/config/bench_config.hpp"
#include "devices/modbus/modbus_chamber.hpp"
#include "devices/modbus/modbus_turntable.hpp"
#include "tests/devices/modbus/sim_fixture.hpp"
#include "tests/process.hpp"

namespace {

namespace fs = std::filesystem;
using modbus_test::deg;
using namespace std::chrono_literals;
using testing::HasSubstr;
using testing::MatchesRegex;

const std::string bench_config = std::string(BENCH_SOURCE_DIR) + "/configs/bench.sim.yaml";

TEST(Devsim, ServesEveryDeviceOfTheBenchConfigUntilSigterm) {
  test_process::Child devsim(
      {BENCH_EXECUTABLE, "devsim", "--bench", bench_config, "--time-scale", "20"});
  std::map<std::string, std::uint16_t> ports;
  const std::regex line(R"((turntable|chamber|power) modbus-tcp 127\.0\.0\.1:(\d+))");
  for (int i = 0; i < 3; ++i) {
    // 10 s bounds the wait on a real pipe; the servers bind in milliseconds.
    const std::optional<std::string> text = devsim.read_line(10s);
    ASSERT_TRUE(text) << "devsim printed " << i << " endpoint lines";
    std::smatch m;
    ASSERT_TRUE(std::regex_match(*text, m, line)) << *text;
    ports[m[1]] = static_cast<std::uint16_t>(std::stoi(m[2]));
  }
  ASSERT_EQ(ports.size(), 3u);

  // The project's drivers against it, on the same time scale (their own clock).
  const auto config = devices::config::load_bench_config(bench_config);
  devices::ScaledClock clock(20.0);
  devices::modbus::Endpoint table_end = config.turntable->endpoint;
  table_end.port = ports["turntable"];
  devices::modbus::ModbusTurntable table("turntable", config.turntable->profile, table_end,
                                         config.turntable->options, config.turntable_limits, clock);
  table.connect();
  table.activate();
  // 10 deg at 10 deg/s^2: 2 s of triangle profile and 1 s of settling: 0.15 s real at x20.
  ASSERT_FALSE(table.move_to(devices::Axis::outer, 10.0 * deg).wait(60s));
  EXPECT_NEAR(table.read().axes[0].angle_rad, 10.0 * deg, 0.001 * deg);  // the tolerance
  table.deactivate();
  devices::modbus::Endpoint chamber_end = config.chamber->endpoint;
  chamber_end.port = ports["chamber"];
  devices::modbus::ModbusChamber chamber("chamber", config.chamber->profile, chamber_end,
                                         config.chamber->options, config.chamber_limits, clock);
  chamber.connect();
  EXPECT_NEAR(chamber.read().air_temp_c, 20.0, 0.05);  // the F4 shows tenths

  const test_process::RunResult r = devsim.finish(SIGTERM);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST(Devsim, PrintsJsonLinesWithJson) {
  test_process::Child devsim({BENCH_EXECUTABLE, "devsim", "--bench", bench_config, "--json"});
  const std::optional<std::string> text = devsim.read_line(10s);
  ASSERT_TRUE(text);
  const auto j = nlohmann::json::parse(*text);
  EXPECT_EQ(j.at("device"), "turntable");
  EXPECT_EQ(j.at("protocol"), "modbus-tcp");
  EXPECT_THAT(j.at("address").get<std::string>(), MatchesRegex(R"(127\.0\.0\.1:[0-9]+)"));
  EXPECT_EQ(devsim.finish(SIGINT).exit_code, 0);
}

TEST(Devsim, RefusesABadConfigWithFileLineAndKey) {
  const fs::path dir = fs::temp_directory_path() / ("devsim-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path file = dir / "bench.yaml";
  std::ofstream(file) << "site:\n  latitude_deg: 29.5\ndevices:\n  power:\n"
                      << "    profile: " << BENCH_SOURCE_DIR
                      << "/configs/devices/power-relay.yaml\n"
                      << "    endpoint: tcp://127.0.0.1:port\n    imu_output: output_1\n";
  const test_process::RunResult r =
      test_process::run({BENCH_EXECUTABLE, "devsim", "--bench", file.string()});
  fs::remove_all(dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_THAT(r.err, MatchesRegex("bench: .*bench.yaml:6:devices.power.endpoint: bad endpoint: "
                                  "port 'port' is not an integer\n"));
}

TEST(Devsim, HelpExitsZero) {
  const test_process::RunResult r = test_process::run({BENCH_EXECUTABLE, "devsim", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("--time-scale"));
}

}  // namespace
