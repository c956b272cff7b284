#include "devices/recording/sample_csv.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/input_error.hpp"

namespace {

namespace fs = std::filesystem;
using devices::InputError;
using devices::recording::read_samples_csv;
using devices::recording::write_samples_csv;
using testing::HasSubstr;

constexpr const char* header =
    "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps,temp_c\n";

// A valid row at 100 Hz: t = 0.01 * k [s], small increments, 25 deg C.
std::string row(int k) {
  return std::to_string(0.01 * k) + ",1e-7,-2e-7,3e-7,0.0001,-0.0002,0.098,25\n";
}

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

// Owns a fresh directory per test under testing::TempDir(), removed afterwards.
class SampleCsv : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) / (std::string("sample_csv_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write_text(const std::string& name, const std::string& text) const {
    fs::path file = dir_ / name;
    std::ofstream out(file, std::ios::binary);
    out << text;
    return file;
  }

  // Expects the reader to refuse `text` with an InputError naming the file, "line N" and a
  // keyword of the reason.
  void expect_refused(const std::string& text, int line, const std::string& keyword) const {
    const fs::path file = write_text("bad.csv", text);
    try {
      read_samples_csv(file);
      ADD_FAILURE() << "accepted a file that should be refused for: " << keyword;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string()));
      EXPECT_THAT(e.what(), HasSubstr(":line " + std::to_string(line) + ": "));
      EXPECT_THAT(e.what(), HasSubstr(keyword));
      EXPECT_EQ(e.file(), file.string());
      EXPECT_EQ(e.location(), "line " + std::to_string(line));
    }
  }

  fs::path dir_;
};

TEST_F(SampleCsv, RoundTripIsBitExact) {
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  // Any finite bit pattern: subnormals, huge and tiny magnitudes, both signs.
  const auto any_finite = [&rng] {
    while (true) {
      const double value = std::bit_cast<double>(rng());
      if (std::isfinite(value)) return value;
    }
  };
  std::vector<alignment::ImuSample> samples;
  for (int k = 0; k < 2000; ++k) {
    alignment::ImuSample s;
    s.t_s = 1234.5 + 0.0025 * k;  // regular 400 Hz, but not round numbers
    if (k % 2 == 0) {
      s.dtheta = Eigen::Vector3d(any_finite(), any_finite(), any_finite());
      s.dv = Eigen::Vector3d(any_finite(), any_finite(), any_finite());
    } else {
      s.dtheta = 1e-5 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
      s.dv = 1e-2 * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
    }
    s.temp_c = -40.0 + 100.0 * std::abs(uniform(rng));
    samples.push_back(s);
  }
  // The extremes, written out: smallest subnormal, smallest normal, largest, negative zero.
  samples[1].dtheta = Eigen::Vector3d(std::numeric_limits<double>::denorm_min(),
                                      -std::numeric_limits<double>::denorm_min(),
                                      std::numeric_limits<double>::min());
  samples[1].dv = Eigen::Vector3d(std::numeric_limits<double>::max(),
                                  std::numeric_limits<double>::lowest(), -0.0);
  samples[1].temp_c = -1e-300;

  const fs::path file = dir_ / "round_trip.csv";
  write_samples_csv(file, samples);
  const auto back = read_samples_csv(file);

  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    SCOPED_TRACE("sample " + std::to_string(i));
    EXPECT_TRUE(same_bits(back[i].t_s, samples[i].t_s));
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_TRUE(same_bits(back[i].dtheta[axis], samples[i].dtheta[axis]));
      EXPECT_TRUE(same_bits(back[i].dv[axis], samples[i].dv[axis]));
    }
    EXPECT_TRUE(same_bits(back[i].temp_c, samples[i].temp_c));
  }
}

TEST_F(SampleCsv, WritesTheDocumentedHeader) {
  const fs::path file = dir_ / "one.csv";
  alignment::ImuSample s;
  s.t_s = 0.5;
  write_samples_csv(file, std::vector{s});
  std::ifstream in(file);
  std::string first_line;
  std::getline(in, first_line);
  EXPECT_EQ(first_line + "\n", header);
}

TEST_F(SampleCsv, AtomicWriteLeavesNoTmpFileBehind) {
  const fs::path file = dir_ / "atomic.csv";
  std::vector<alignment::ImuSample> samples(3);
  for (int k = 0; k < 3; ++k)
    samples[static_cast<std::size_t>(k)].t_s = 0.01 * (k + 1);
  write_samples_csv(file, samples);
  write_samples_csv(file, samples);  // replaces an existing file too

  EXPECT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(dir_ / "atomic.csv.tmp"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(SampleCsv, WriteFailureThrowsSystemErrorNamingThePath) {
  const fs::path file = dir_ / "no_such_dir" / "out.csv";
  alignment::ImuSample s;
  try {
    write_samples_csv(file, std::vector{s});
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(file.string()));
    EXPECT_EQ(e.code(), std::errc::no_such_file_or_directory);
  }
}

TEST_F(SampleCsv, ReadsColumnsInAnyOrder) {
  const fs::path file =
      write_text("reordered.csv",
                 "temp_c,dv_z_mps,t_s,dtheta_z_rad,dv_x_mps,dtheta_x_rad,dv_y_mps,dtheta_y_rad\n"
                 "25.5,9.8,0.01,3,4,1,5,2\n"
                 "26.5,19.8,0.02,13,14,11,15,12\n");
  const auto samples = read_samples_csv(file);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].t_s, 0.01);
  EXPECT_EQ(samples[0].dtheta, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(samples[0].dv, Eigen::Vector3d(4, 5, 9.8));
  EXPECT_EQ(samples[0].temp_c, 25.5);
  EXPECT_EQ(samples[1].t_s, 0.02);
  EXPECT_EQ(samples[1].dtheta, Eigen::Vector3d(11, 12, 13));
  EXPECT_EQ(samples[1].dv, Eigen::Vector3d(14, 15, 19.8));
  EXPECT_EQ(samples[1].temp_c, 26.5);
}

TEST_F(SampleCsv, IgnoresCommentLinesBeforeTheHeader) {
  const fs::path file = write_text("comments.csv", "# imu: serial 1234\n# rate_hz: 100\n#\n" +
                                                       std::string(header) + row(1) + row(2));
  const auto samples = read_samples_csv(file);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[1].t_s, 0.02);
}

TEST_F(SampleCsv, AcceptsCrlfLineEnds) {
  std::string text = "# made on Windows\n" + std::string(header) + row(1) + row(2) + row(3);
  for (std::size_t at = text.find('\n'); at != std::string::npos; at = text.find('\n', at + 2)) {
    text.insert(at, "\r");
  }
  const auto samples = read_samples_csv(write_text("crlf.csv", text));
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[2].t_s, 0.03);
  EXPECT_EQ(samples[2].temp_c, 25.0);
}

// A spreadsheet on an old Mac writes a byte-order mark and bare CR line ends: the header then
// read as one column "temp_c\r0.010000,...".
TEST_F(SampleCsv, AcceptsAByteOrderMarkWithBareCrLineEnds) {
  std::string text = "\xEF\xBB\xBF" + std::string(header) + row(1) + row(2) + row(3);
  std::replace(text.begin(), text.end(), '\n', '\r');
  const auto samples = read_samples_csv(write_text("cr.csv", text));
  ASSERT_EQ(samples.size(), 3u);
  EXPECT_EQ(samples[2].t_s, 0.03);
}

// A NUL byte (a file cut by a crash, or not text at all): its line and byte offset, and nothing
// of the bytes quoted.
TEST_F(SampleCsv, RefusesANulByteNamingItsLineAndOffset) {
  const std::string rows = std::string(header) + row(1) + row(2);
  expect_refused(rows + "0.03,1e-7," + std::string(2, '\0') + ",3e-7,0.0001,-0.0002,0.098,25\n", 4,
                 "a NUL byte at byte offset " + std::to_string(rows.size() + 10));
}

TEST_F(SampleCsv, RefusesInvalidUtf8NamingItsLineAndOffset) {
  expect_refused(std::string(header) + row(1) + "# caf\xe9\n", 3, "invalid UTF-8 byte 0xe9");
}

TEST_F(SampleCsv, AcceptsEmptyTrailingLineOrNoFinalNewline) {
  EXPECT_EQ(read_samples_csv(write_text("trailing.csv", header + row(1) + row(2) + "\n")).size(),
            2u);
  std::string unterminated = header + row(1) + row(2);
  unterminated.pop_back();
  EXPECT_EQ(read_samples_csv(write_text("unterminated.csv", unterminated)).size(), 2u);
}

TEST_F(SampleCsv, AcceptsIntervalJitterWithinTolerance) {
  // 0.05 % jitter, half the 0.1 % tolerance: rounding of a counter time stamp stays far below.
  const std::string text = std::string(header) + "0.01,0,0,0,0,0,0,0\n0.02,0,0,0,0,0,0,0\n" +
                           "0.030005,0,0,0,0,0,0,0\n0.04,0,0,0,0,0,0,0\n";
  EXPECT_EQ(read_samples_csv(write_text("jitter.csv", text)).size(), 4u);
}

TEST_F(SampleCsv, ReadsSixtyThousandRows) {
  // Size of a 10 min record at 100 Hz; the reader parses in memory (see tests/perf for timing).
  std::vector<alignment::ImuSample> samples(60000);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    samples[k].t_s = 0.01 * static_cast<double>(k + 1);
    samples[k].dv.z() = 0.098;
  }
  const fs::path file = dir_ / "long.csv";
  write_samples_csv(file, samples);
  const auto back = read_samples_csv(file);
  ASSERT_EQ(back.size(), samples.size());
  EXPECT_EQ(back.back().t_s, samples.back().t_s);
}

TEST_F(SampleCsv, RefusesFileThatCannotBeOpened) {
  const fs::path file = dir_ / "missing.csv";
  try {
    read_samples_csv(file);
    ADD_FAILURE() << "read a missing file";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file.string()));
    EXPECT_THAT(e.what(), HasSubstr("cannot be read: No such file or directory"));
    EXPECT_EQ(e.location(), "");
  }
}

TEST_F(SampleCsv, RefusesEmptyFile) {
  expect_refused("", 1, "no header");
}

TEST_F(SampleCsv, RefusesFileWithOnlyComments) {
  expect_refused("# a\n# b\n", 3, "no header");
}

TEST_F(SampleCsv, RefusesMissingColumnNamingIt) {
  expect_refused("# meta\nt_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_z_mps\n" + row(1),
                 2, "missing column(s) in the header: dv_y_mps, temp_c");
}

TEST_F(SampleCsv, RefusesUnknownColumnNamingIt) {
  expect_refused(
      "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_z_mps,temp_c,gps_week\n", 1,
      "unknown column 'gps_week'");
}

TEST_F(SampleCsv, RefusesDuplicatedColumnNamingIt) {
  expect_refused("t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_mps,dv_y_mps,dv_x_mps,temp_c\n",
                 1, "duplicated column 'dv_x_mps'");
}

TEST_F(SampleCsv, RefusesHeaderWithoutRows) {
  expect_refused("# meta\n" + std::string(header), 2, "no samples");
}

TEST_F(SampleCsv, RefusesRowWithWrongFieldCount) {
  expect_refused(header + row(1) + row(2) + "0.03,0,0,0,0,0,0\n" + row(4), 4,
                 "row has 7 fields, the header has 8");
  expect_refused(header + row(1) + "0.02,0,0,0,0,0,0,0,0\n", 3, "row has 9 fields");
}

TEST_F(SampleCsv, RefusesNonNumericFieldQuotingItAndNamingColumn) {
  expect_refused(header + row(1) + row(2) + "0.03,0,0,0,0,1.5x,0,0\n", 4,
                 "'1.5x' in column dv_y_mps is not a number");
  expect_refused(header + row(1) + "0.02,0,0,,0,0,0,0\n", 3, "'' in column dtheta_z_rad");
}

TEST_F(SampleCsv, RefusesOutOfRangeNumber) {
  expect_refused(header + row(1) + "0.02,0,0,0,0,0,1e999,0\n", 3,
                 "'1e999' in column dv_z_mps is out of the range");
}

TEST_F(SampleCsv, RefusesNanNamingColumn) {
  expect_refused(header + row(1) + row(2) + "0.03,0,nan,0,0,0,0,0\n", 4,
                 "NaN in column dtheta_y_rad");
}

TEST_F(SampleCsv, RefusesInfinityNamingColumn) {
  expect_refused(header + row(1) + "0.02,0,0,0,0,0,0,-inf\n", 3, "infinite value in column temp_c");
}

TEST_F(SampleCsv, RefusesTimeGoingBackwards) {
  expect_refused(header + row(1) + row(2) + row(3) + row(2), 5,
                 "time goes backwards: t_s 0.02 after 0.03");
}

TEST_F(SampleCsv, RefusesTimeThatDoesNotAdvance) {
  expect_refused(header + row(1) + row(2) + row(2), 4,
                 "time does not advance: t_s 0.02 after 0.02");
}

TEST_F(SampleCsv, RefusesIrregularIntervalAsLostSample) {
  // Row 4 is missing: the interval doubles from 0.01 s to 0.02 s.
  expect_refused(header + row(1) + row(2) + row(3) + row(5), 5,
                 "sample interval 0.02 s differs from 0.01 s: a lost or repeated sample?");
  // 0.2 % off, twice the tolerance.
  expect_refused(
      std::string(header) + "0.01,0,0,0,0,0,0,0\n0.02,0,0,0,0,0,0,0\n" + "0.03002,0,0,0,0,0,0,0\n",
      4, "sample interval 0.01002 s differs from 0.01 s");
}

TEST_F(SampleCsv, RefusesEmptyLineBetweenRows) {
  expect_refused(header + row(1) + "\n" + row(2), 3, "empty line between rows");
}

TEST_F(SampleCsv, RefusesCommentAfterTheHeader) {
  expect_refused(header + row(1) + "# late note\n" + row(2), 3, "comment line after the header");
}

TEST(InputError, FormatsFileLocationAndReason) {
  const InputError with_location("bench.yaml", "key turntable.axes[0].rate", "must be > 0");
  EXPECT_STREQ(with_location.what(), "bench.yaml:key turntable.axes[0].rate: must be > 0");
  EXPECT_EQ(with_location.reason(), "must be > 0");
  const InputError without_location("rec.csv", "", "cannot open: No such file or directory");
  EXPECT_STREQ(without_location.what(), "rec.csv: cannot open: No such file or directory");
}

}  // namespace
