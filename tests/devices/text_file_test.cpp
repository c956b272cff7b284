// The one reader of config-like files: regular files only, refused at once otherwise (a FIFO
// must not hold the reader), and a size limit that holds for files that report no size.
#include "devices/text_file.hpp"

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using devices::read_text_file;
using testing::HasSubstr;

class TextFile : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) / (std::string("text_file_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// The reason read_text_file(file, max) gives (fails the test when it reads the file).
  static std::string refusal(const fs::path& file, std::size_t max = devices::max_text_file_bytes) {
    try {
      read_text_file(file, max);
    } catch (const devices::InputError& e) {
      EXPECT_EQ(e.file(), file.string());
      return e.what();
    }
    ADD_FAILURE() << file << " was read";
    return {};
  }

  fs::path dir_;
};

TEST_F(TextFile, ReadsARegularFileWhole) {
  constexpr char raw[] = "name: x\n\0binary\xff too\n";
  const std::string text(raw, sizeof raw - 1);
  test_text::write_text(dir_ / "a.yaml", text);
  EXPECT_EQ(read_text_file(dir_ / "a.yaml"), text);
}

// Without a writer, a FIFO's open would wait for one for ever: the daemon's API once did.
TEST_F(TextFile, RefusesAFifoAtOnceNamingIt) {
  const fs::path fifo = dir_ / "campaign.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THAT(refusal(fifo), HasSubstr(fifo.string() + ": is a FIFO (named pipe), not a file"));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST_F(TextFile, RefusesADeviceAndADirectoryNamingWhatTheyAre) {
  EXPECT_THAT(refusal("/dev/zero"), HasSubstr("/dev/zero: is a character device, not a file"));
  EXPECT_THAT(refusal(dir_), HasSubstr("is a directory, not a file"));
  EXPECT_THAT(refusal(dir_ / "none.yaml"), HasSubstr("cannot be read: No such file"));
}

TEST_F(TextFile, RefusesAFileOverTheLimitNamingIt) {
  test_text::write_text(dir_ / "max.yaml", std::string(devices::max_text_file_bytes, '#'));
  EXPECT_EQ(read_text_file(dir_ / "max.yaml").size(), devices::max_text_file_bytes);
  test_text::write_text(dir_ / "big.yaml", std::string(devices::max_text_file_bytes + 1, '#'));
  EXPECT_THAT(refusal(dir_ / "big.yaml"),
              HasSubstr("is 1048577 bytes, over the limit of 1048576 bytes"));
}

// /proc files say they hold 0 bytes: the limit is kept while reading too.
TEST_F(TextFile, KeepsTheLimitForAFileThatReportsNoSize) {
  EXPECT_THAT(refusal("/proc/self/maps", 64), HasSubstr("is longer than the limit of 64 bytes"));
}

// ---------------------------------------------------------------------------------------------
// TextLineReader: the recordings' reader, line by line in bounded memory.

/// Every line a TextLineReader gives of `file`, with its number.
std::vector<std::pair<std::size_t, std::string>> lines_of(const fs::path& file,
                                                          std::size_t max_line) {
  devices::TextLineReader reader(file, max_line);
  std::vector<std::pair<std::size_t, std::string>> lines;
  while (const auto line = reader.next())
    lines.emplace_back(reader.line_number(), std::string(*line));
  return lines;
}

/// The reason a TextLineReader gives for `file` (fails the test when it reads it all).
std::string line_refusal(const fs::path& file,
                         std::size_t max_line = devices::max_text_line_bytes) {
  try {
    lines_of(file, max_line);
  } catch (const devices::InputError& e) {
    EXPECT_EQ(e.file(), file.string());
    return e.what();
  }
  ADD_FAILURE() << file << " was read";
  return {};
}

// The lines are take_line()'s, wherever the reads cut the text: a CRLF split between two reads
// is one line end, a CR last in the file is one too, and a last line needs no end.
TEST_F(TextFile, LineReaderSplitsLinesAsTakeLineAcrossReads) {
  for (const std::size_t cut : {std::size_t{65535}, std::size_t{65536}, std::size_t{65537}}) {
    SCOPED_TRACE(cut);
    // A first line that ends just before, at or after a read's end, with CRLF, then all kinds.
    std::string text = std::string(cut - 1, 'a') + "\r\nb\rc\n\n\r\nd\r" + std::string(70000, 'e') +
                       "\r\n" + std::string(3, 'f') + "\r";
    text += "g";
    test_text::write_text(dir_ / "lines.csv", text);
    std::vector<std::pair<std::size_t, std::string>> expected;
    std::string_view rest = text;
    while (const auto line = devices::take_line(rest))
      expected.emplace_back(expected.size() + 1, std::string(*line));
    EXPECT_EQ(lines_of(dir_ / "lines.csv", 80000), expected);
  }
  test_text::write_text(dir_ / "cr.csv", "h\r");
  EXPECT_EQ(lines_of(dir_ / "cr.csv", 80000),
            (std::vector<std::pair<std::size_t, std::string>>{{1, "h"}}));
}

TEST_F(TextFile, LineReaderRefusesWhatIsNoRegularFileAtOnce) {
  const fs::path fifo = dir_ / "record.log";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(line_refusal(fifo),
              HasSubstr(fifo.string() + ": is a FIFO (named pipe), not a file"));
  EXPECT_THAT(line_refusal("/dev/zero"), HasSubstr("/dev/zero: is a character device, not a file"));
  EXPECT_THAT(line_refusal(dir_), HasSubstr("is a directory, not a file"));
  EXPECT_THAT(line_refusal(dir_ / "none.log"), HasSubstr("cannot be read: No such file"));
}

// A line longer than the limit is refused once the limit is passed, without reading further (a
// regular file of a device's endless output); a NUL byte is named by its line and its offset in
// the file, not in the line or in the read.
TEST_F(TextFile, LineReaderRefusesALongLineAndWhatIsNotText) {
  test_text::write_text(dir_ / "long.log", "a\n" + std::string(100, 'b') + "\n");
  EXPECT_EQ(lines_of(dir_ / "long.log", 100).size(), 2U);
  EXPECT_THAT(line_refusal(dir_ / "long.log", 99), HasSubstr(":line 2: longer than 99 bytes"));
  test_text::write_text(dir_ / "endless.log", "a\n" + std::string(std::size_t{1} << 20, 'b'));
  EXPECT_THAT(line_refusal(dir_ / "endless.log"), HasSubstr(":line 2: longer than 65536 bytes"));
  test_text::write_text(dir_ / "zeros.log", std::string(std::size_t{1} << 20, '\0'));
  EXPECT_THAT(line_refusal(dir_ / "zeros.log"), HasSubstr(":line 1: a NUL byte at byte offset 0"));
  std::string late = std::string(100000, 'x') + "\n" + std::string(10, 'y');
  late += '\0';
  test_text::write_text(dir_ / "late.log", late);
  EXPECT_THAT(line_refusal(dir_ / "late.log", 200000),
              HasSubstr(":line 2: a NUL byte at byte offset 100011"));
}

}  // namespace
