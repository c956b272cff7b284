// Register maps and bench configs are data, validated at start-up: the shipped ones load, and
// every kind of malformed file is refused with its file, line and key named.
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "devices/modbus/endpoint.hpp"
#include "devices/modbus/profile_loader.hpp"
#include "tests/devices/modbus/sim_fixture.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using devices::InputError;
using devices::modbus::load_profile;
using testing::HasSubstr;

/// A scratch directory with a devices/ subfolder, removed afterwards.
class ConfigFiles : public testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("bench-config-test-" + std::to_string(::getpid()) + "-" +
                                     testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_ / "devices");
    for (const char* p : {"turntable-3axis", "chamber-watlow-f4", "power-relay"}) {
      fs::copy_file(fs::path(BENCH_SOURCE_DIR) / "configs" / "devices" / (std::string(p) + ".yaml"),
                    dir_ / "devices" / (std::string(p) + ".yaml"));
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) {
    fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  /// The message of the InputError that loading `file` throws (fails the test otherwise).
  template <class Load>
  std::string error_of(Load load) {
    try {
      load();
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no InputError";
    return {};
  }

  fs::path dir_;
};

// A small valid profile, to be broken one way per test.
const char* const good_profile = R"(profile: t
kind: chamber
registers:
  - {name: temperature, table: holding, address: 100, type: int16, access: ro}
  - {name: set_point, table: holding, address: 300, type: int16, access: rw}
)";

TEST_F(ConfigFiles, ShippedProfilesLoad) {
  for (const char* p :
       {"turntable-3axis", "chamber-watlow-f4", "chamber-watlow-f4t", "power-relay"}) {
    const auto map = modbus_test::shipped_profile(p);
    EXPECT_EQ(map.name, p);
    EXPECT_FALSE(map.registers.empty());
  }
  const auto f4 = modbus_test::shipped_profile("chamber-watlow-f4");
  EXPECT_EQ(f4.at("temperature").address, 100);
  EXPECT_EQ(f4.at("set_point").address, 300);
  EXPECT_EQ(f4.at("decimals").address, 606);
  EXPECT_EQ(f4.at("set_point").decimals_from, "decimals");
  const auto f4t = modbus_test::shipped_profile("chamber-watlow-f4t");
  EXPECT_EQ(f4t.at("set_point").type, devices::modbus::ValueType::float32);
  EXPECT_EQ(f4t.at("set_point").word_order, devices::modbus::WordOrder::low_first);
}

TEST_F(ConfigFiles, ValidProfileLoads) {
  const auto map = load_profile(write("p.yaml", good_profile));
  EXPECT_EQ(map.at("set_point").access, devices::modbus::Access::read_write);
  EXPECT_EQ(map.at("set_point").line, 5);
}

TEST_F(ConfigFiles, OverlappingRegistersAreRefused) {
  // An int32 at 299 takes 299 and 300, where set_point is.
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: x, table: holding, address: 299, type: int32, "
                                         "access: rw}\n");
  const std::string msg = error_of([&] { load_profile(p); });
  EXPECT_THAT(msg, HasSubstr(p.string() + ":6:registers[2].address"));
  EXPECT_THAT(msg, HasSubstr("overlaps set_point"));
}

TEST_F(ConfigFiles, SameAddressInAnotherTableIsNoOverlap) {
  EXPECT_NO_THROW(load_profile(write(
      "p.yaml",
      std::string(good_profile) + "  - {name: x, table: input, address: 300, type: int16}\n")));
}

TEST_F(ConfigFiles, UnknownTypeIsRefused) {
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: x, table: holding, address: 7, type: int24, "
                                         "access: rw}\n");
  const std::string msg = error_of([&] { load_profile(p); });
  EXPECT_THAT(msg, HasSubstr(":6:registers[2].type"));
  EXPECT_THAT(msg, HasSubstr("unknown type 'int24'"));
}

TEST_F(ConfigFiles, MissingFieldIsRefused) {
  const fs::path p =
      write("p.yaml",
            std::string(good_profile) + "  - {name: x, table: holding, type: int16, access: rw}\n");
  const std::string msg = error_of([&] { load_profile(p); });
  EXPECT_THAT(msg, HasSubstr(":6:registers[2].address: missing key"));
}

TEST_F(ConfigFiles, HoldingRegisterMustSayWhoWritesIt) {
  const fs::path p =
      write("p.yaml",
            std::string(good_profile) + "  - {name: x, table: holding, address: 7, type: int16}\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("registers[2].access: missing key"));
}

TEST_F(ConfigFiles, UnknownKeyIsRefused) {
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: x, table: holding, address: 7, type: int16, "
                                         "access: rw, scael: 2}\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("registers[2].scael: unknown key"));
}

TEST_F(ConfigFiles, DuplicateNameIsRefused) {
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: set_point, table: holding, address: 7, "
                                         "type: int16, access: rw}\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("duplicate register name 'set_point'"));
}

TEST_F(ConfigFiles, BoolIsOnlyForBitTables) {
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: x, table: holding, address: 7, type: bool, "
                                         "access: rw}\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("registers[2].type"));
}

TEST_F(ConfigFiles, ProfileMissingADriversRegisterIsRefused) {
  const fs::path p = write("p.yaml", R"(profile: t
kind: chamber
registers:
  - {name: temperature, table: holding, address: 100, type: int16, access: ro}
)");
  EXPECT_THAT(error_of([&] { load_profile(p); }),
              HasSubstr(":registers: a chamber profile needs the register 'set_point'"));
}

TEST_F(ConfigFiles, DecimalsFromMustNameAnIntegerRegister) {
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: x, table: holding, address: 7, type: int16, "
                                         "access: rw, decimals_from: nowhere}\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("registers[2].decimals_from"));
}

TEST_F(ConfigFiles, BitBeyondTheWordIsRefused) {
  const fs::path p = write("p.yaml", std::string(good_profile) +
                                         "  - {name: x, table: holding, address: 7, type: uint16, "
                                         "access: rw, bits: {a: 16}}\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("registers[2].bits.a"));
}

TEST_F(ConfigFiles, YamlSyntaxErrorNamesTheLine) {
  const fs::path p = write("p.yaml", "profile: t\nkind: [chamber\n");
  EXPECT_THAT(error_of([&] { load_profile(p); }), HasSubstr("YAML syntax error"));
}

// --- bench configs ---------------------------------------------------------------------------

const char* const good_bench = R"(site:
  latitude_deg: 29.5
devices:
  turntable:
    profile: turntable-3axis
    endpoint: tcp://127.0.0.1:0
  chamber:
    profile: chamber-watlow-f4
    endpoint: rtu:///dev/ttyUSB0?baud=9600&parity=N&data=8&stop=1&unit=1
  power:
    profile: power-relay
    endpoint: tcp://127.0.0.1:0
    imu_output: output_1
limits:
  turntable:
    outer: {continuous: true, max_rate_dps: 20, max_accel_dps2: 10, in_position_tolerance_deg: 0.001, settle_time_s: 1}
    middle: {min_deg: -90, max_deg: 90, max_rate_dps: 10, max_accel_dps2: 10, in_position_tolerance_deg: 0.001, settle_time_s: 1}
    inner: {min_deg: -180, max_deg: 180, max_rate_dps: 10, max_accel_dps2: 10, in_position_tolerance_deg: 0.001, settle_time_s: 1}
  chamber:
    min_set_point_c: -45
    max_set_point_c: 65
    max_ramp_c_per_min: 2
    safe_set_point_c: 20
    stable_band_c: 0.2
    stable_time_s: 300
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST_F(ConfigFiles, ShippedBenchConfigLoads) {
  const auto b =
      devices::config::load_bench_config(fs::path(BENCH_SOURCE_DIR) / "configs" / "bench.sim.yaml");
  ASSERT_TRUE(b.turntable && b.chamber && b.power);
  EXPECT_EQ(b.turntable->endpoint.port, 0);
  EXPECT_EQ(b.power->imu_output, "output_1");
  EXPECT_TRUE(b.turntable_limits.axes[0].continuous);
  EXPECT_NEAR(b.turntable_limits.axes[1].max_rad, 90.0 * modbus_test::deg, 1e-15);
  EXPECT_EQ(b.chamber->options.poll_interval, std::chrono::seconds(1));
}

TEST_F(ConfigFiles, SimulationTakesAUnitItsThermalConstantsAndAChamberOffset) {
  // The shipped simulated bench's config (its profiles are beside it here too) with the keys.
  const std::string shipped =
      test_text::read_text(fs::path(BENCH_SOURCE_DIR) / "configs" / "bench.sim.yaml");
  const std::string with = replaced(
      shipped, "  seed: 1\n",
      "  seed: 1\n  unit_seed: 7\n  imu_thermal: {inner_on_tau_s: 1200, self_heating_c: 1.8}\n"
      "  air_reading_offset_c: -0.1\n");
  const auto b = devices::config::load_bench_config(write("bench.yaml", with));
  ASSERT_TRUE(b.simulation);
  EXPECT_EQ(b.simulation->unit_seed, 7U);
  EXPECT_EQ(b.simulation->inner_on_tau_s, 1200.0);
  EXPECT_EQ(b.simulation->self_heating_c, 1.8);
  EXPECT_FALSE(b.simulation->inner_off_tau_s);
  EXPECT_EQ(b.simulation->air_reading_offset_c, -0.1);
  EXPECT_THAT(error_of([&] {
                devices::config::load_bench_config(
                    write("bad.yaml", replaced(with, "inner_on_tau_s: 1200", "inner_tau_s: 1200")));
              }),
              HasSubstr("simulation.imu_thermal"));
  EXPECT_THAT(error_of([&] {
                devices::config::load_bench_config(
                    write("bad.yaml", replaced(with, "offset_c: -0.1", "offset_c: 9")));
              }),
              HasSubstr("simulation.air_reading_offset_c"));
}

TEST_F(ConfigFiles, ValidBenchConfigLoads) {
  const auto b = devices::config::load_bench_config(write("bench.yaml", good_bench));
  ASSERT_TRUE(b.chamber);
  EXPECT_EQ(b.chamber->endpoint.kind, devices::modbus::Endpoint::Kind::rtu);
  EXPECT_EQ(b.chamber->endpoint.baud, 9600);
  EXPECT_EQ(b.chamber->profile.name, "chamber-watlow-f4");
}

TEST_F(ConfigFiles, StoredBenchConfigReadsItsTextsAndNoFile) {
  const fs::path file = write("bench.yaml", good_bench);
  const auto loaded = devices::config::load_bench_config(file);
  // The texts a campaign stores (the config and its three profiles), then the files gone.
  ASSERT_EQ(loaded.sources.size(), 4U);
  fs::remove_all(dir_);
  const auto stored = devices::config::stored_bench_config(file, loaded.sources);
  EXPECT_EQ(stored.sources, loaded.sources);
  ASSERT_TRUE(stored.chamber && stored.turntable && stored.power);
  EXPECT_EQ(stored.chamber->profile.name, "chamber-watlow-f4");
  EXPECT_EQ(stored.chamber->endpoint.baud, 9600);
  EXPECT_EQ(stored.turntable->profile.registers.size(), loaded.turntable->profile.registers.size());

  auto without_profile = loaded.sources;
  without_profile.erase((dir_ / "devices" / "power-relay.yaml").string());
  EXPECT_THAT(error_of([&] { devices::config::stored_bench_config(file, without_profile); }),
              HasSubstr("no stored text of " + (dir_ / "devices" / "power-relay.yaml").string()));
  EXPECT_THAT(error_of([&] { devices::config::stored_bench_config(dir_ / "other.yaml", {}); }),
              HasSubstr("other.yaml: no stored text of the bench config"));
}

TEST_F(ConfigFiles, BadEndpointIsRefused) {
  const fs::path p = write("bench.yaml", replaced(good_bench, "tcp://127.0.0.1:0\n  chamber",
                                                  "tcp://127.0.0.1\n  chamber"));
  const std::string msg = error_of([&] { devices::config::load_bench_config(p); });
  EXPECT_THAT(msg, HasSubstr(p.string() + ":6:devices.turntable.endpoint: bad endpoint"));
}

TEST_F(ConfigFiles, OutOfRangeLimitIsRefused) {
  const fs::path p =
      write("bench.yaml", replaced(good_bench, "max_set_point_c: 65", "max_set_point_c: 650"));
  const std::string msg = error_of([&] { devices::config::load_bench_config(p); });
  EXPECT_THAT(msg, HasSubstr(":21:limits.chamber.max_set_point_c: 650 is outside"));
}

TEST_F(ConfigFiles, SafeSetPointOutsideTheRangeIsRefused) {
  const fs::path p =
      write("bench.yaml", replaced(good_bench, "safe_set_point_c: 20", "safe_set_point_c: 80"));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr("limits.chamber.safe_set_point_c"));
}

TEST_F(ConfigFiles, InvertedAxisRangeIsRefused) {
  const fs::path p = write(
      "bench.yaml", replaced(good_bench, "min_deg: -90, max_deg: 90", "min_deg: 90, max_deg: -90"));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr("limits.turntable.middle.max_deg: max_deg must be above min_deg"));
}

TEST_F(ConfigFiles, MissingLimitIsRefused) {
  const fs::path p = write("bench.yaml", replaced(good_bench, "    stable_time_s: 300\n", ""));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr("limits.chamber.stable_time_s: missing key"));
}

TEST_F(ConfigFiles, ProfileOfTheWrongKindIsRefused) {
  const fs::path p = write(
      "bench.yaml", replaced(good_bench, "profile: chamber-watlow-f4", "profile: power-relay"));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr(":8:devices.chamber.profile: profile power-relay is for a power_switch"));
}

TEST_F(ConfigFiles, MissingProfileFileIsRefused) {
  const fs::path p = write("bench.yaml", replaced(good_bench, "profile: chamber-watlow-f4",
                                                  "profile: chamber-watlow-f5"));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr("devices.chamber.profile: no profile file"));
}

TEST_F(ConfigFiles, UnknownImuOutputIsRefused) {
  const fs::path p =
      write("bench.yaml", replaced(good_bench, "imu_output: output_1", "imu_output: output_9"));
  EXPECT_THAT(
      error_of([&] { devices::config::load_bench_config(p); }),
      HasSubstr(":13:devices.power.imu_output: profile power-relay has no coil 'output_9'"));
}

TEST_F(ConfigFiles, ContradictoryUnitIsRefused) {
  const fs::path p = write("bench.yaml", replaced(good_bench, "unit=1\n", "unit=1\n    unit: 2\n"));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr("devices.chamber.unit: unit 2 contradicts"));
}

TEST_F(ConfigFiles, UnknownDeviceIsRefused) {
  const fs::path p = write("bench.yaml", replaced(good_bench, "  power:\n", "  powr:\n"));
  EXPECT_THAT(error_of([&] { devices::config::load_bench_config(p); }),
              HasSubstr("devices.powr: unknown key"));
}

TEST_F(ConfigFiles, BadProfileInsideABenchConfigNamesTheProfile) {
  std::ofstream(dir_ / "devices" / "power-relay.yaml", std::ios::app)
      << "  - {name: extra, table: coil, address: 0, access: rw}\n";
  const std::string msg =
      error_of([&] { devices::config::load_bench_config(write("bench.yaml", good_bench)); });
  EXPECT_THAT(msg, HasSubstr((dir_ / "devices" / "power-relay.yaml").string()));
  EXPECT_THAT(msg, HasSubstr("overlaps output_1"));
}

// --- endpoints -------------------------------------------------------------------------------

TEST(ModbusEndpoint, ParsesTcpAndRtu) {
  using devices::modbus::parse_endpoint;
  const auto t = parse_endpoint("tcp://127.0.0.1:1502?unit=7");
  EXPECT_EQ(t.host, "127.0.0.1");
  EXPECT_EQ(t.port, 1502);
  EXPECT_EQ(t.unit, 7);
  EXPECT_EQ(t.address(), "127.0.0.1:1502");
  const auto r = parse_endpoint("rtu:///dev/ttyUSB0?baud=115200&parity=E&data=8&stop=2&unit=3");
  EXPECT_EQ(r.device, "/dev/ttyUSB0");
  EXPECT_EQ(r.baud, 115200);
  EXPECT_EQ(r.parity, 'E');
  EXPECT_EQ(r.stop_bits, 2);
  EXPECT_EQ(r.unit, 3);
  EXPECT_EQ(r.to_string(), "rtu:///dev/ttyUSB0?baud=115200&parity=E&data=8&stop=2&unit=3");
}

TEST(ModbusEndpoint, RefusesMalformedUris) {
  using devices::modbus::parse_endpoint;
  for (const char* bad : {"udp://1.2.3.4:5", "tcp://host", "tcp://host:70000", "rtu://ttyS0",
                          "rtu:///dev/ttyS0?parity=X", "rtu:///dev/ttyS0?unit=0",
                          "tcp://h:1?speed=3", "tcp://h:1?unit"}) {
    EXPECT_THROW(parse_endpoint(bad), std::invalid_argument) << bad;
  }
}

}  // namespace
