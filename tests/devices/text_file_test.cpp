// The one reader of config-like files: regular files only, refused at once otherwise (a FIFO
// must not hold the reader), and a size limit that holds for files that report no size.
#include "devices/text_file.hpp"

#include <chrono>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "devices/input_error.hpp"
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

}  // namespace
