// The one check of text where it enters (devices/text.hpp) and the one YAML loader
// (devices/config/yaml_node.hpp) that every config, profile, campaign and coefficient file goes
// through: invalid UTF-8, NUL bytes, duplicate keys, second documents and deep nesting.
#include "devices/text.hpp"

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "devices/config/bench_config.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using devices::find_text_fault;
using devices::InputError;
using testing::HasSubstr;

TEST(Text, AcceptsWellFormedUtf8OfEveryLength) {
  EXPECT_FALSE(find_text_fault("plain ASCII, tab\t and line\n"));
  EXPECT_FALSE(find_text_fault("\xC3\xA9tape \xE2\x88\x92 \xF0\x9F\x99\x82 \xF4\x8F\xBF\xBF"));
  EXPECT_FALSE(find_text_fault(""));
}

TEST(Text, FindsTheFirstBadByteAndItsOffset) {
  struct Case {
    std::string text;
    std::size_t offset;
    std::string what;
  };
  const std::vector<Case> cases{
      {"ab\xE9tape", 2, "invalid UTF-8 byte 0xe9"},          // Latin-1
      {"x\xC0\xAF", 1, "invalid UTF-8 byte 0xc0"},           // overlong '/'
      {"x\xE0\x80\xAF", 1, "invalid UTF-8 byte 0xe0"},       // overlong 3-byte form
      {"\xED\xA0\x80", 0, "invalid UTF-8 byte 0xed"},        // surrogate U+D800
      {"ok\xF4\x90\x80\x80", 2, "invalid UTF-8 byte 0xf4"},  // above U+10FFFF
      {"\xC3\xA9\xC3", 2, "invalid UTF-8 byte 0xc3"},        // cut short at the end
      {"\xBF", 0, "invalid UTF-8 byte 0xbf"},                // a lone continuation byte
      {std::string("a\0b", 3), 1, "a NUL byte"},
  };
  for (const Case& c : cases) {
    const auto fault = find_text_fault(c.text);
    ASSERT_TRUE(fault) << c.what;
    EXPECT_EQ(fault->offset, c.offset) << c.what;
    EXPECT_THAT(fault->what, HasSubstr(c.what));
  }
}

TEST(Text, ReplacesEachBadByteForOutput) {
  EXPECT_EQ(devices::valid_utf8("caf\xE9!"), "caf\xEF\xBF\xBD!");
  EXPECT_EQ(devices::valid_utf8("\xC3\xA9"), "\xC3\xA9");
  EXPECT_FALSE(find_text_fault(devices::valid_utf8("\xFF\xFE\xED\xA0\x80")));
}

// A submitted path or a serial may hold a line end or a terminal's escape sequence: printed as
// they are, they forge a log line or recolour the reader's terminal.
TEST(Text, PrintableEscapesControlsAndBadBytesAndKeepsTheRest) {
  EXPECT_EQ(devices::printable("a.yaml\n2026-12-25 [error] forged"),
            "a.yaml\\n2026-12-25 [error] forged");
  EXPECT_EQ(devices::printable("SN\x1b[31m1\r\t\x7f"), "SN\\x1b[31m1\\r\\t\\x7f");
  EXPECT_EQ(devices::printable("back\\slash"), "back\\\\slash");
  EXPECT_EQ(devices::printable("\xc2\x9b"
                               "2J"),
            "\\u009b2J");                                // C1 CSI
  EXPECT_EQ(devices::printable("caf\xe9"), "caf\\xe9");  // not UTF-8
  EXPECT_EQ(devices::printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(devices::printable("\xc3\xa9 \xe2\x84\x83 ok"), "\xc3\xa9 \xe2\x84\x83 ok");
}

TEST(Text, TitlesHaveALengthAndNoControlCharacter) {
  EXPECT_FALSE(devices::title_fault("Table 2, 90\xC2\xB0, cold \xE2\x88\x92 warm"));
  EXPECT_FALSE(devices::title_fault(std::string(100, 'x')));
  // 100 characters of two bytes each: the limit counts characters, not bytes.
  std::string wide;
  for (int i = 0; i < 100; ++i)
    wide += "\xC3\xA9";
  EXPECT_FALSE(devices::title_fault(wide));
  EXPECT_THAT(devices::title_fault(std::string(101, 'x')).value_or(""), HasSubstr("101"));
  EXPECT_THAT(devices::title_fault("").value_or(""), HasSubstr("empty"));
  EXPECT_THAT(devices::title_fault("a\tb").value_or(""), HasSubstr("control character"));
  EXPECT_THAT(devices::title_fault("a\x7F").value_or(""), HasSubstr("control character"));
  EXPECT_THAT(devices::title_fault("a\xC2\x85").value_or(""), HasSubstr("control character"));
  EXPECT_THAT(devices::title_fault("a\xE9").value_or(""), HasSubstr("0xe9 at byte offset 1"));
}

// One check of a serial wherever one enters: printable ASCII of a plate, never a control
// character, a space or an empty text.
TEST(Text, SerialsAreLettersDigitsAndAFewMarks) {
  for (const std::string& serial : {std::string("SIM-0001"), std::string("IMU_42.b"),
                                    std::string("0012"), std::string("null"), std::string(64, 'A')})
    EXPECT_EQ(devices::serial_fault(serial), std::nullopt) << serial;
  for (const std::string& serial :
       {std::string(), std::string(65, 'A'), std::string("IMU\x1b[31m"), std::string("IMU 42"),
        std::string("IMU\n42"), std::string("IMU-\xc3\xa9"), std::string("a/b")}) {
    const auto fault = devices::serial_fault(serial);
    ASSERT_TRUE(fault.has_value()) << devices::printable(serial);
    EXPECT_THAT(*fault, testing::HasSubstr("is not a serial number (1 to 64 letters, digits"));
  }
}

TEST(Text, SplitsLinesAtLfCrlfAndBareCr) {
  std::string_view rest = "a\nb\r\nc\rd";
  std::vector<std::string_view> lines;
  while (const auto line = devices::take_line(rest))
    lines.push_back(*line);
  EXPECT_THAT(lines, testing::ElementsAre("a", "b", "c", "d"));
}

TEST(Text, NamesTheLineOfABadByteInAFile) {
  try {
    devices::check_text_file("one\r\ntwo\rthree\n\xFF", "f.csv");
    ADD_FAILURE() << "accepted a byte 0xff";
  } catch (const InputError& e) {
    EXPECT_EQ(e.location(), "line 4");
    EXPECT_THAT(e.what(), HasSubstr("f.csv:line 4: an invalid UTF-8 byte 0xff at byte offset 15"));
  }
}

// Owns a fresh directory per test; YAML files are written there and loaded.
class YamlLoader : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(testing::TempDir()) / (std::string("yaml_loader_") + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The InputError's what() when loading `text` (empty when it loads).
  std::string refusal(const std::string& text) const {
    const fs::path file = dir_ / "f.yaml";
    test_text::write_text(file, text);
    try {
      devices::config::load_yaml_file(file);
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(file.string() + ":"));
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(YamlLoader, RefusesAKeyGivenTwiceInABlockMap) {
  EXPECT_THAT(refusal("a: 1\nb:\n  c: 1\n  d: 2\n  c: 3\n"),
              HasSubstr("f.yaml:5:b.c: key given twice in one map (first at line 3)"));
}

TEST_F(YamlLoader, RefusesAKeyGivenTwiceInAFlowMap) {
  EXPECT_THAT(refusal("steps:\n  - position: {outer_deg: 0, outer_deg: 5}\n"),
              HasSubstr("f.yaml:2:steps[0].position.outer_deg: key given twice"));
  // The same key quoted is the same key.
  EXPECT_THAT(refusal("a: 1\n\"a\": 2\n"), HasSubstr("f.yaml:2:a: key given twice"));
}

TEST_F(YamlLoader, AcceptsTheSameKeyInDifferentMaps) {
  EXPECT_EQ(refusal("a: {x: 1}\nb: {x: 2}\nl:\n  - {x: 1}\n  - {x: 2}\n"), "");
}

TEST_F(YamlLoader, RefusesASecondDocument) {
  EXPECT_THAT(refusal("a: 1\n---\na: 2\n"), HasSubstr("f.yaml:2: a second YAML document"));
}

TEST_F(YamlLoader, RefusesAMapAsAKey) {
  EXPECT_THAT(refusal("? {x: 1}\n: 2\n"), HasSubstr("a map key must be a single value"));
}

TEST_F(YamlLoader, NamesTheLineOfTooDeepNesting) {
  const std::string text = "a: " + std::string(5000, '[') + std::string(5000, ']') + "\n";
  const std::string why = refusal(text);
  EXPECT_THAT(why, HasSubstr("f.yaml:1: YAML nested too deep"));
  EXPECT_THAT(why, testing::Not(HasSubstr("bad file")));
}

TEST_F(YamlLoader, RefusesALatin1ByteWithItsLineAndOffset) {
  EXPECT_THAT(refusal("a: 1\nname: \xE9tape\n"),
              HasSubstr("f.yaml:line 2: an invalid UTF-8 byte 0xe9 at byte offset 11"));
}

TEST_F(YamlLoader, RefusesANulOrASurrogateFromAnEscape) {
  const fs::path file = dir_ / "f.yaml";
  test_text::write_text(file, "include: \"a.yaml\\0b\"\n");
  const auto root = devices::config::load_yaml_file(file);
  try {
    root["include"].as_string();
    ADD_FAILURE() << "a NUL in a value was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("f.yaml:1:include: the value holds a NUL byte at byte offset 6"));
  }
  EXPECT_THAT(refusal("a: \"\\ud800\"\n"), HasSubstr("f.yaml:1"));
  EXPECT_THAT(refusal("b:\n  \"k\\0\": 1\n"), HasSubstr("f.yaml:2:b: a key holds a NUL byte"));
}

// The bench config of the finding: the second max_set_point_c used to be silently dropped, and
// a 50 deg C soak ran against a 30 deg C limit.
TEST_F(YamlLoader, RefusesABenchConfigWithMaxSetPointTwice) {
  std::string text = test_text::read_text(fs::path(BENCH_SOURCE_DIR) / "configs/bench.sim.yaml");
  const std::string line = "    max_set_point_c: 65\n";
  const auto at = text.find(line);
  ASSERT_NE(at, std::string::npos);
  text.insert(at + line.size(), "    max_set_point_c: 30\n");
  fs::create_directory_symlink(fs::path(BENCH_SOURCE_DIR) / "configs/devices", dir_ / "devices");
  const fs::path file = dir_ / "bench.yaml";
  test_text::write_text(file, text);
  try {
    devices::config::load_bench_config(file);
    ADD_FAILURE() << "a key given twice was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(":limits.chamber.max_set_point_c: key given twice"));
  }
}

}  // namespace
