#include "devices/recording/sample_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <system_error>

#include "devices/atomic_file.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace devices::recording {
namespace {

constexpr std::size_t column_count = sample_csv_columns.size();
using Fields = std::array<double, column_count>;

// Values of one sample in the order of sample_csv_columns.
Fields to_fields(const alignment::ImuSample& s) {
  return {s.t_s, s.dtheta.x(), s.dtheta.y(), s.dtheta.z(), s.dv.x(), s.dv.y(), s.dv.z(), s.temp_c};
}

alignment::ImuSample from_fields(const Fields& f) {
  alignment::ImuSample s;
  s.t_s = f[0];
  s.dtheta = Eigen::Vector3d(f[1], f[2], f[3]);
  s.dv = Eigen::Vector3d(f[4], f[5], f[6]);
  s.temp_c = f[7];
  return s;
}

void append_number(std::string& out, double value) {
  // 32 chars hold the longest shortest-form double ("-2.2250738585072014e-308" has 24).
  char buffer[32];
  const auto result = std::to_chars(std::begin(buffer), std::end(buffer), value);
  out.append(buffer, result.ptr);
}

// Shortest round-trip text, so a message shows exactly the value read.
std::string exact_text(double value) {
  std::string text;
  append_number(text, value);
  return text;
}

// Nine significant digits: enough for an interval, without the rounding noise of t1 - t0.
std::string rounded_text(double value) {
  char buffer[32];
  const auto result =
      std::to_chars(std::begin(buffer), std::end(buffer), value, std::chars_format::general, 9);
  return std::string(buffer, result.ptr);
}

// Spaces and tabs around a field are hand-editing noise, not part of a name or a number:
// from_chars would refuse a leading space.
std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

// Parses one file line by line; every fault throws InputError with the current line number.
class Parser {
 public:
  explicit Parser(const std::filesystem::path& file) : file_(file.string()), lines_(file) {}

  std::size_t parse(const std::function<void(const alignment::ImuSample&)>& on_sample) {
    std::string_view line;
    do {
      if (!next_line(line)) {
        fail(line_ + 1, "no header line (the file is empty or holds only comments)");
      }
      // A UTF-8 byte order mark (spreadsheet exports write one) is not part of the header.
      if (line_ == 1 && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);
    } while (line.starts_with('#'));
    parse_header(line);
    const std::size_t header_line = line_;

    std::size_t count = 0;
    double previous = 0.0;
    double first_interval = 0.0;
    std::size_t blank_line = 0;  // the first empty line after the rows, if any
    while (next_line(line)) {
      if (trim(line).empty()) {
        if (blank_line == 0) blank_line = line_;
        continue;
      }
      // Empty lines are fine at the very end only; between rows they would hide a gap.
      if (blank_line != 0) fail(blank_line, "empty line between rows");
      if (line.starts_with('#')) {
        fail(line_, "comment line after the header (comments are allowed only before it)");
      }
      const alignment::ImuSample sample = from_fields(parse_row(line));
      if (count > 0) {
        // Time stamps come from the IMU's sample counter, so they must rise strictly.
        if (!(sample.t_s > previous)) {
          fail(line_, std::string(sample.t_s < previous ? "time goes backwards"
                                                        : "time does not advance") +
                          ": t_s " + exact_text(sample.t_s) + " after " + exact_text(previous));
        }
        const double interval = sample.t_s - previous;
        // The file names no nominal rate, so the first interval is the reference. A counter gives
        // a constant interval up to rounding; beyond the tolerance a sample is lost or repeated.
        if (count == 1) {
          first_interval = interval;
        } else if (std::abs(interval - first_interval) >
                   sample_interval_tolerance * first_interval) {
          fail(line_, "sample interval " + rounded_text(interval) + " s differs from " +
                          rounded_text(first_interval) + " s: a lost or repeated sample?");
        }
      }
      previous = sample.t_s;
      ++count;
      on_sample(sample);
    }
    if (count == 0) fail(header_line, "no samples: the header is not followed by any row");
    return count;
  }

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& reason) const {
    throw InputError(file_, "line " + std::to_string(line), reason);
  }

  // Takes the next line without its end (LF, CRLF or a bare CR); false at the end of the file.
  bool next_line(std::string_view& line) {
    const auto next = lines_.next();
    if (!next) return false;
    line = *next;
    line_ = lines_.line_number();
    return true;
  }

  // Maps the header's names to sample_csv_columns. Nine or more names must hit an unknown or a
  // duplicated one before position reaches column_count, so column_at_ cannot overflow.
  void parse_header(std::string_view line) {
    std::array<bool, column_count> seen{};
    std::size_t position = 0;
    for (std::size_t start = 0;; ++position) {
      const auto comma = line.find(',', start);
      const std::string_view name = trim(line.substr(start, comma - start));
      const auto* it = std::find(sample_csv_columns.begin(), sample_csv_columns.end(), name);
      if (it == sample_csv_columns.end()) {
        std::string expected;
        for (const auto column : sample_csv_columns) {
          expected += (expected.empty() ? "" : ",") + std::string(column);
        }
        fail(line_, "unknown column " + quoted_excerpt(name) + " in the header (expected " +
                        expected + ")");
      }
      const auto column = static_cast<std::size_t>(it - sample_csv_columns.begin());
      if (seen[column]) fail(line_, "duplicated column " + quoted_excerpt(name) + " in the header");
      seen[column] = true;
      column_at_[position] = column;
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    std::string missing;
    for (std::size_t column = 0; column < column_count; ++column) {
      if (!seen[column]) {
        missing += (missing.empty() ? "" : ", ") + std::string(sample_csv_columns[column]);
      }
    }
    if (!missing.empty()) fail(line_, "missing column(s) in the header: " + missing);
  }

  // Splits a row at commas (no quoting: numbers never hold one) and parses each field into the
  // slot its header name gives.
  Fields parse_row(std::string_view line) const {
    std::array<std::string_view, column_count> texts;
    std::size_t count = 0;
    // Count every field, not just the first eight, so the message gives the real number.
    for (std::size_t start = 0;; ++count) {
      const auto comma = line.find(',', start);
      if (count < column_count) texts[count] = line.substr(start, comma - start);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    ++count;
    if (count != column_count) {
      fail(line_, "row has " + std::to_string(count) + " fields, the header has " +
                      std::to_string(column_count));
    }
    Fields values{};
    for (std::size_t position = 0; position < column_count; ++position) {
      const std::size_t column = column_at_[position];
      values[column] = parse_number(texts[position], sample_csv_columns[column]);
    }
    return values;
  }

  double parse_number(std::string_view raw, std::string_view column) const {
    const std::string_view text = trim(raw);
    const char* const end = text.data() + text.size();
    double value = 0.0;
    // from_chars ignores the locale, so a German or French host reads "0.5" the same way. It
    // takes "nan" and "inf" as numbers, hence the explicit checks below.
    const auto result = std::from_chars(text.data(), end, value);
    if (result.ec == std::errc::result_out_of_range) {
      fail(line_, quoted_excerpt(text) + " in column " + std::string(column) +
                      " is out of the range of a double");
    }
    if (result.ec != std::errc() || result.ptr != end) {
      fail(line_, quoted_excerpt(text) + " in column " + std::string(column) + " is not a number");
    }
    if (std::isnan(value)) fail(line_, "NaN in column " + std::string(column));
    if (std::isinf(value)) fail(line_, "infinite value in column " + std::string(column));
    return value;
  }

  std::string file_;
  TextLineReader lines_;
  std::size_t line_ = 0;
  // column_at_[i] is the index into sample_csv_columns of the file's i-th column.
  std::array<std::size_t, column_count> column_at_{};
};

}  // namespace

void write_samples_csv(const std::filesystem::path& file,
                       std::span<const alignment::ImuSample> samples) {
  std::string text;
  // About 24 characters per number at worst; one reservation avoids regrowing a large buffer.
  text.reserve(128 + samples.size() * column_count * 25);
  for (std::size_t column = 0; column < column_count; ++column) {
    text += sample_csv_columns[column];
    text += column + 1 < column_count ? ',' : '\n';
  }
  for (const auto& sample : samples) {
    const Fields fields = to_fields(sample);
    for (std::size_t column = 0; column < column_count; ++column) {
      append_number(text, fields[column]);
      text += column + 1 < column_count ? ',' : '\n';
    }
  }

  // A reader sees the old or the new file, never a torn one.
  write_file_atomically(file, text, "write_samples_csv");
}

std::size_t read_samples_csv(const std::filesystem::path& file,
                             const std::function<void(const alignment::ImuSample&)>& on_sample) {
  return Parser(file).parse(on_sample);
}

std::vector<alignment::ImuSample> read_samples_csv(const std::filesystem::path& file) {
  std::vector<alignment::ImuSample> samples;
  read_samples_csv(file, [&](const alignment::ImuSample& s) { samples.push_back(s); });
  return samples;
}

}  // namespace devices::recording
