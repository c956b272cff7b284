#include "devices/can/candump_log.hpp"

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "devices/can/imu_decoder.hpp"
#include "devices/input_error.hpp"

namespace {

namespace fs = std::filesystem;
using devices::can::Frame;
using ::testing::HasSubstr;

class CandumpLog : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::path(::testing::TempDir()) /
        ("candump_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write_text(const std::string& name, const std::string& text) const {
    fs::path file = dir_ / name;
    std::ofstream(file) << text;
    return file;
  }

  fs::path dir_;
};

Frame frame(canid_t id, std::initializer_list<std::uint8_t> data, bool fd = false,
            std::int64_t ns = 1'000'000'000) {
  Frame f;
  f.raw.can_id = id;
  f.fd = fd;
  f.raw.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.raw.data);
  f.timestamp_ns = ns;
  return f;
}

TEST_F(CandumpLog, WritesCandumpsOwnNotation) {
  const fs::path file = dir_ / "a.log";
  {
    devices::can::CandumpWriter w(file, "vcan0");
    w.write(frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF}, false, 1436509052249713000));
    w.write(frame(0x1ABCDEF0 | CAN_EFF_FLAG, {0x00}));
    w.write(frame(0x7FF, {}));
    Frame fd = frame(
        0x104, {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88, 0x99, 0xAA, 0xBB, 0xCC}, true);
    fd.raw.flags = CANFD_BRS;
    w.write(fd);
    w.finish();
    EXPECT_EQ(w.frames(), 4u);
  }
  std::ifstream in(file);
  std::string l1;
  std::string l2;
  std::string l3;
  std::string l4;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::getline(in, l4);
  // The lines candump -l prints for these frames (can-utils lib.c).
  EXPECT_EQ(l1, "(1436509052.249713) vcan0 123#DEADBEEF");
  EXPECT_EQ(l2, "(0000000001.000000) vcan0 1ABCDEF0#00");
  EXPECT_EQ(l3, "(0000000001.000000) vcan0 7FF#");
  EXPECT_EQ(l4, "(0000000001.000000) vcan0 104##1112233445566778899AABBCC");
}

// The writer composes the line itself: it must be the one candump's printf format gives, for
// every time stamp an int64 of nanoseconds holds (zero-padded, never cut, signs as printf puts
// them).
TEST_F(CandumpLog, WritesTheLineOfCandumpsPrintfFormatForAnyTimeStamp) {
  const std::vector<std::int64_t> stamps = {0,
                                            999,
                                            1'000'000'000,
                                            1436509052249713000,
                                            std::numeric_limits<std::int64_t>::max(),
                                            -1500,
                                            -12'345'678'901'234'567,
                                            std::numeric_limits<std::int64_t>::min()};
  const fs::path file = dir_ / "stamps.log";
  Frame fd = frame(0x104, {}, true);
  fd.raw.len = 64;
  for (std::uint8_t i = 0; i < 64; ++i)
    fd.raw.data[i] = static_cast<std::uint8_t>(0xF0 + i);
  {
    devices::can::CandumpWriter w(file, "can0");
    for (const std::int64_t ns : stamps) {
      fd.timestamp_ns = ns;
      w.write(fd);
    }
    w.finish();
  }
  std::ifstream in(file);
  for (const std::int64_t ns : stamps) {
    char expected[256];
    std::snprintf(expected, sizeof expected, "(%010lld.%06lld) can0 %s",
                  static_cast<long long>(ns / 1000000000),
                  static_cast<long long>((ns % 1000000000) / 1000),
                  devices::can::format_frame(fd).c_str());
    std::string line;
    ASSERT_TRUE(std::getline(in, line)) << ns;
    EXPECT_EQ(line, expected) << ns;
  }
  EXPECT_EQ(devices::can::format_frame(fd).size(), 3U + 2U + 1U + 128U);
}

TEST_F(CandumpLog, RoundTripsFramesBitExact) {
  std::mt19937_64 rng(4);
  std::vector<Frame> written;
  const fs::path file = dir_ / "b.log";
  {
    devices::can::CandumpWriter w(file);
    for (int i = 0; i < 2000; ++i) {
      Frame f;
      f.fd = i % 3 == 0;
      f.raw.can_id = static_cast<canid_t>(rng() % 0x800);
      if (i % 5 == 0) f.raw.can_id = static_cast<canid_t>(rng() % 0x20000000) | CAN_EFF_FLAG;
      const std::array<std::uint8_t, 8> fd_lengths{8, 12, 16, 20, 24, 32, 48, 64};
      f.raw.len = f.fd ? fd_lengths[rng() % 8] : static_cast<std::uint8_t>(rng() % 9);
      if (f.fd) f.raw.flags = static_cast<std::uint8_t>(rng() % 4);
      for (int k = 0; k < f.raw.len; ++k)
        f.raw.data[k] = static_cast<std::uint8_t>(rng());
      f.timestamp_ns = 1700000000000000000 + i * 5000000LL;
      written.push_back(f);
      w.write(f);
    }
    w.finish();
  }
  const auto read = devices::can::read_candump(file);
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    ASSERT_EQ(read[i].raw.can_id, written[i].raw.can_id) << i;
    ASSERT_EQ(read[i].fd, written[i].fd);
    ASSERT_EQ(read[i].raw.len, written[i].raw.len);
    ASSERT_EQ(read[i].raw.flags, written[i].fd ? written[i].raw.flags : 0);
    ASSERT_EQ(0, std::memcmp(read[i].raw.data, written[i].raw.data, read[i].raw.len));
    ASSERT_EQ(read[i].timestamp_ns, written[i].timestamp_ns);  // microseconds survive
  }
}

TEST_F(CandumpLog, RefusesMalformedLinesNamingThem) {
  const std::pair<const char*, const char*> bad[] = {
      {"can0 123#00", "expected '(SECONDS.MICROS)"},
      {"(12.5) can0 123#00", "bad time stamp"},
      {"(1.000000) can0 12#00", "3 (standard) or 8 (extended)"},
      {"(1.000000) can0 12G#00", "bad identifier"},
      {"(1.000000) can0 123#0", "bad payload length"},
      {"(1.000000) can0 123#00112233445566778899", "bad payload length"},
      {"(1.000000) can0 123##1"
       "00112233445566778899",
       "bad payload length"},  // FD 10 bytes
      {"(1.000000) can0 123#ZZ", "bad payload byte"},
      {"(1.000000) can0 123#R", "remote frames"},
      {"(1.000000) can0", "expected 'IFACE FRAME'"},
  };
  for (const auto& [line, reason] : bad) {
    const auto file = write_text("bad.log", std::string("(1.000000) can0 100#00\n") + line + "\n");
    try {
      devices::can::read_candump(file);
      ADD_FAILURE() << "accepted: " << line;
    } catch (const devices::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("bad.log:line 2: ")) << line;
      EXPECT_THAT(e.what(), HasSubstr(reason)) << line;
    }
  }
  EXPECT_THROW(devices::can::read_candump(write_text("empty.log", "\n")), devices::InputError);
  EXPECT_THROW(devices::can::read_candump(dir_ / "missing.log"), devices::InputError);
}

TEST_F(CandumpLog, RefusesATimeStampBeyondTheNanosecondClock) {
  // Frames keep nanoseconds in an int64 (up to 9223372036.854775807 s): the last whole second
  // that fits with any microseconds is 9223372035; the next one would overflow.
  const auto last =
      devices::can::read_candump(write_text("last.log", "(9223372035.999999) can0 123#00\n"));
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].timestamp_ns, 9223372035999999000);
  try {
    devices::can::read_candump(write_text("late.log", "(55555555551.000000) can0 123#00\n"));
    ADD_FAILURE() << "accepted a time stamp beyond the year 2262";
  } catch (const devices::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("late.log:line 1: "));
    EXPECT_THAT(e.what(), HasSubstr("out of range"));
  }
}

// A log that is not text: the byte's line and offset, before any reason could quote it.
TEST_F(CandumpLog, RefusesANulOrInvalidByteWithItsLineAndOffset) {
  const std::string first = "(1.000000) can0 100#00\n";
  for (const std::string& garbage : {std::string("(1.0\xFF"), std::string("(1.0\0", 5)}) {
    const auto file = write_text("bad.log", first + garbage + "00000) can0 100#00\n");
    try {
      devices::can::read_candump(file);
      ADD_FAILURE() << "accepted a byte that is not text";
    } catch (const devices::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("bad.log:line 2: ")) << e.what();
      EXPECT_THAT(e.what(), HasSubstr("at byte offset " + std::to_string(first.size() + 4)));
    }
  }
}

/// Runs a command and returns its standard output; empty when it fails.
std::string run(const std::string& command) {
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe.get())) > 0)
    out.append(buf.data(), n);
  return out;
}

TEST_F(CandumpLog, ThirdPartyToolsReadTheLogAndDecodeItAsWeDo) {
  if (run(std::string(PYTHON3) + " -c 'import can, canmatrix; print(1)' 2>/dev/null") != "1\n") {
    GTEST_SKIP() << PYTHON3 << " with python3-can and python3-canmatrix is not installed";
  }
  // A recorded stream of both framings: 200 samples classic, then 200 as CAN FD.
  std::mt19937_64 rng(8);
  const fs::path file = dir_ / "trial.log";
  std::vector<devices::can::DecodedSample> ours;
  {
    devices::can::CandumpWriter w(file);
    for (int fd = 0; fd < 2; ++fd) {
      devices::can::ImuFraming framing;
      framing.fd = fd == 1;
      devices::can::ImuDecoder decoder(framing, 200.0);
      std::normal_distribution<double> noise(0.0, 1e-4);
      devices::can::IncrementQuantizer q;
      for (std::uint32_t k = 1; k <= 200; ++k) {
        alignment::ImuSample s;
        s.dtheta = Eigen::Vector3d(noise(rng), 3e-7, -noise(rng));
        s.dv = Eigen::Vector3d(0.0012 + noise(rng), -0.0003, 0.049);
        s.temp_c = 21.3 + noise(rng);
        const auto e =
            devices::can::encode(q.next(s, k, devices::can::imu_status::powered_up), framing);
        for (int i = 0; i < e.count; ++i) {
          Frame f = e.frames[static_cast<std::size_t>(i)];
          f.timestamp_ns = 1700000000000000000 + (fd * 200 + k) * 5000000LL;
          w.write(f);
          if (auto got = decoder.feed(f)) ours.push_back(*got);
        }
      }
    }
    w.finish();
  }
  const std::string script =
      std::string(BENCH_SOURCE_DIR) + "/tests/devices/can/read_log_third_party.py";
  const std::string dbc = std::string(BENCH_SOURCE_DIR) + "/configs/can/imu.dbc";
  const auto json = nlohmann::json::parse(
      run(std::string(PYTHON3) + " " + script + " " + dbc + " " + file.string() + " 2>/dev/null"));
  ASSERT_EQ(json.size(), 200u * 4 + 200u);  // python-can read every frame
  // Each sample's last frame (classic block 3, or the FD frame) closes it: compare all of its
  // signals, decoded by canmatrix from the DBC, with ours. Same integer times the same factor
  // in binary floating point: equal to the last bit or within 1e-15 relative.
  std::size_t sample = 0;
  for (const auto& j : json) {
    const auto id = j["id"].get<int>();
    if (id != 0x103 && id != 0x104) continue;
    ASSERT_LT(sample, ours.size());
    const auto& s = ours[sample];
    const auto& sig = j["signals"];
    EXPECT_EQ(j["fd"].get<bool>(), id == 0x104);
    EXPECT_NEAR(sig["Temperature"].get<double>(), s.sample.temp_c, 1e-12);
    EXPECT_EQ(sig["PoweredUp"].get<double>(), 1.0);
    const double counter = sig["Seq3"].get<double>() + 256.0 * sig["CounterHigh"].get<double>();
    EXPECT_EQ(counter, static_cast<double>(s.counter));
    if (id == 0x104) {
      EXPECT_NEAR(sig["DThetaX"].get<double>(), s.sample.dtheta.x(),
                  1e-15 + 1e-15 * std::abs(s.sample.dtheta.x()));
      EXPECT_NEAR(sig["DVY"].get<double>(), s.sample.dv.y(), 1e-15);
      EXPECT_NEAR(sig["DVZ"].get<double>(), s.sample.dv.z(), 1e-15);
    }
    ++sample;
  }
  EXPECT_EQ(sample, ours.size());
  // And the classic blocks 0-2 decode to our increments too.
  const auto& block0 = json[0]["signals"];
  EXPECT_NEAR(block0["DThetaX"].get<double>(), ours[0].sample.dtheta.x(), 1e-15);
  const auto& block2 = json[2]["signals"];
  EXPECT_NEAR(block2["DVZ"].get<double>(), ours[0].sample.dv.z(), 1e-15);
}

}  // namespace
