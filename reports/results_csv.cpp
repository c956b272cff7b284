#include "reports/results_csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_map>
#include <utility>
#include <vector>

#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace reports {
namespace {

using procedures::CompensationSet;
using procedures::Start;

// The columns a results CSV may have, in the order docs/report-format.md lists them.
enum class Column : std::size_t {
  series = 0,
  start,
  position,
  heading,
  compensation,
  truth,
  table,
};
constexpr std::size_t column_count = 7;

struct ColumnSpec {
  const char* name;
  bool required;
};
constexpr std::array<ColumnSpec, column_count> column_specs{{{"series", true},
                                                             {"start", true},
                                                             {"position_deg", true},
                                                             {"heading_deg", true},
                                                             {"compensation", false},
                                                             {"truth_deg", false},
                                                             {"table", false}}};

constexpr std::size_t absent = std::numeric_limits<std::size_t>::max();

// The largest |angle| a row may give [deg]: two turns either way holds every way of writing a
// heading (0..360, -180..180, 359.9 beside 0.1); beyond it a value is a typo or garbage, and
// statistics over 1e308 would overflow to no value at all.
constexpr double max_angle_deg = 720.0;

const char* column_name(Column column) {
  return column_specs[static_cast<std::size_t>(column)].name;
}

// "series, start, ..., table": what an unknown column could have been.
std::string known_columns() {
  std::string names;
  for (const auto& spec : column_specs) {
    names += (names.empty() ? "" : ", ") + std::string(spec.name);
  }
  return names;
}

// An InputError's location: "line N", or "line N, column NAME" for one field.
std::string line_text(std::size_t line) {
  return "line " + std::to_string(line);
}

std::string at(std::size_t line, std::string_view column) {
  return line_text(line) + ", column " + std::string(column);
}

// Spaces and tabs around a field are not part of it (a table typed by hand).
std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

// Every comma separates two fields: no quoting (documented), so a field cannot hold one.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t begin = 0;
  while (true) {
    const auto comma = line.find(',', begin);
    fields.push_back(trim(line.substr(
        begin, comma == std::string_view::npos ? std::string_view::npos : comma - begin)));
    if (comma == std::string_view::npos) return fields;
    begin = comma + 1;
  }
}

// The whole field as a finite double; a leading '+' is allowed, as tables print "+0.016".
std::optional<double> finite_number(std::string_view text) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-') text.remove_prefix(1);
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto result = std::from_chars(text.data(), end, value);
  if (result.ec != std::errc{} || result.ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

// heading - truth wrapped into (-180, 180] [deg], as the runner stores a trial's error.
double wrapped_error_deg(double heading_deg, double truth_deg) {
  double error = std::fmod(heading_deg - truth_deg, 360.0);
  if (error > 180.0) error -= 360.0;
  if (error <= -180.0) error += 360.0;
  return error;
}

// One pass over the file's lines; every error names the file.
class Reader {
 public:
  explicit Reader(const std::filesystem::path& file) : file_(file.string()) {}

  CampaignReport read(const std::string& text) {
    CampaignReport report;
    std::size_t line_number = 0;
    bool header_read = false;
    // Spreadsheets often start their CSV with a UTF-8 byte-order mark: not part of the header.
    std::string_view rest = text;
    if (rest.starts_with("\xEF\xBB\xBF")) rest.remove_prefix(3);
    while (const auto next = devices::take_line(rest)) {
      const std::string_view line = *next;
      ++line_number;
      if (trim(line).empty()) continue;
      if (!header_read) {
        read_header(line, line_number);
        header_read = true;
      } else {
        read_row(report, line, line_number);
      }
    }
    if (!header_read) {
      fail(line_text(1), "empty file: a header line naming the columns comes first");
    }
    if (report.series.empty()) fail(line_text(line_number + 1), "no trials: a header and no rows");
    for (auto& series : report.series) {
      std::vector<double> errors;
      errors.reserve(series.trials.size());
      for (const auto& row : series.trials) {
        errors.push_back(row.error_deg);
      }
      series.statistics = error_statistics(errors);
    }
    return report;
  }

 private:
  [[noreturn]] void fail(const std::string& location, const std::string& reason) const {
    throw devices::InputError(file_, location, reason);
  }

  void read_header(std::string_view line, std::size_t line_number) {
    index_.fill(absent);
    const auto names = split(line);
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string_view name = names[i];
      if (name.empty()) {
        fail(at(line_number, std::to_string(i + 1)), "empty column name");
      }
      std::size_t known = absent;
      for (std::size_t c = 0; c < column_count; ++c) {
        if (name == column_specs[c].name) known = c;
      }
      if (known == absent) {
        fail(at(line_number, devices::quoted_excerpt(name)),
             "unknown column (known: " + known_columns() + ")");
      }
      if (index_[known] != absent) fail(at(line_number, name), "column named twice");
      index_[known] = i;
    }
    for (std::size_t c = 0; c < column_count; ++c) {
      if (column_specs[c].required && index_[c] == absent) {
        fail(at(line_number, column_specs[c].name), "missing required column");
      }
    }
    field_count_ = names.size();
  }

  // The field of `column` in `fields`, empty when the file has no such column.
  std::string_view field(const std::vector<std::string_view>& fields, Column column) const {
    const std::size_t i = index_[static_cast<std::size_t>(column)];
    return i == absent ? std::string_view{} : fields[i];
  }

  std::string_view required_text(const std::vector<std::string_view>& fields, Column column,
                                 std::size_t line_number) const {
    const std::string_view text = field(fields, column);
    if (text.empty()) fail(at(line_number, column_name(column)), "empty field");
    return text;
  }

  double number(std::string_view text, Column column, std::size_t line_number) const {
    const auto value = finite_number(text);
    if (!value) {
      fail(at(line_number, column_name(column)),
           devices::quoted_excerpt(text) + " is not a finite number");
    }
    if (std::abs(*value) > max_angle_deg) {
      fail(at(line_number, column_name(column)),
           devices::quoted_excerpt(text) + " deg is outside -720..720 deg (two turns either way)");
    }
    return *value;
  }

  void read_row(CampaignReport& report, std::string_view line, std::size_t line_number) {
    const auto fields = split(line);
    if (fields.size() != field_count_) {
      fail(line_text(line_number), std::to_string(fields.size()) + " fields where the header has " +
                                       std::to_string(field_count_) +
                                       " (fields are split on every comma, without quoting)");
    }
    const std::string series_name(required_text(fields, Column::series, line_number));
    if (const auto fault = devices::title_fault(series_name)) {
      fail(at(line_number, column_name(Column::series)), "the series' name " + *fault);
    }

    const std::string_view start_text = required_text(fields, Column::start, line_number);
    const auto start = procedures::from_name<Start>(start_text);
    if (!start) {
      fail(at(line_number, column_name(Column::start)),
           "unknown start " + devices::quoted_excerpt(start_text) + " (cold or warm)");
    }

    // Empty optional fields take their defaults, like absent columns.
    CompensationSet compensation = CompensationSet::none;
    if (const auto text = field(fields, Column::compensation); !text.empty()) {
      const auto set = procedures::from_name<CompensationSet>(text);
      if (!set) {
        fail(at(line_number, column_name(Column::compensation)),
             "unknown compensation " + devices::quoted_excerpt(text) +
                 " (none, temperature or temperature+slope)");
      }
      compensation = *set;
    }
    std::string table(field(fields, Column::table));
    if (table.empty()) table = series_name;
    if (const auto fault = devices::title_fault(table)) {
      fail(at(line_number, column_name(Column::table)), "the table's title " + *fault);
    }

    TrialRow row;
    row.position_deg =
        number(required_text(fields, Column::position, line_number), Column::position, line_number);
    row.heading_deg =
        number(required_text(fields, Column::heading, line_number), Column::heading, line_number);
    const auto truth_text = field(fields, Column::truth);
    row.truth_heading_deg =
        truth_text.empty() ? row.position_deg : number(truth_text, Column::truth, line_number);
    row.error_deg = wrapped_error_deg(row.heading_deg, row.truth_heading_deg);
    // A results table has no slope indicator; NaN is "no value" in every report file.
    row.slope_indicator_deg = std::numeric_limits<double>::quiet_NaN();
    row.outcome = procedures::Outcome::pass;

    // All rows of a series are one set of trials: one start and one table, those of the
    // series' first row (every set of the name was made with them).
    const auto [first, new_name] = first_of_name_.try_emplace(series_name, report.series.size());
    if (!new_name) {
      const SeriesReport& s = report.series[first->second];
      if (s.start != *start) {
        fail(at(line_number, column_name(Column::start)),
             "series " + devices::quoted_excerpt(series_name) + " is " +
                 procedures::to_string(s.start) + " on line " +
                 std::to_string(first_line_[first->second]));
      }
      if (s.table != table) {
        fail(at(line_number, column_name(Column::table)),
             "series " + devices::quoted_excerpt(series_name) + " is in table " +
                 devices::quoted_excerpt(s.table) + " on line " +
                 std::to_string(first_line_[first->second]));
      }
    }
    // One series per (name, compensation), found by its key: a file of many series reads in
    // n log n, not in the square of their number.
    const auto [at_key, new_series] =
        series_of_.try_emplace({series_name, compensation}, report.series.size());
    if (new_series) {
      SeriesReport s;
      s.name = series_name;
      s.table = std::move(table);
      s.start = *start;
      s.compensation = compensation;
      report.series.push_back(std::move(s));
      first_line_.push_back(line_number);
    }
    SeriesReport& series = report.series[at_key->second];
    row.trial_index = series.trials.size();
    series.trials.push_back(row);
  }

  std::string file_;
  std::array<std::size_t, column_count> index_{};  // field index of each Column, or `absent`
  std::size_t field_count_ = 0;
  std::vector<std::size_t> first_line_;  // the line each series first appears on
  // The index in report.series of each name's first series, and of each (name, compensation).
  std::unordered_map<std::string, std::size_t> first_of_name_;
  std::map<std::pair<std::string, CompensationSet>, std::size_t> series_of_;
};

}  // namespace

CampaignReport read_results_csv(const std::filesystem::path& file) {
  // One row per alignment, about 150 bytes: 16 MiB is some 100,000 alignments, years of nights.
  constexpr std::size_t max_results_bytes = std::size_t{16} << 20;
  const std::string text = devices::read_text_file(file, max_results_bytes);
  // Checked first, so that no message below can quote bytes that are not text.
  devices::check_text_file(text, file.string());

  CampaignReport report = Reader(file).read(text);
  report.campaign.name = file.stem().string();
  report.campaign.file = file.string();
  report.campaign.state = procedures::CampaignState::complete;
  return report;
}

}  // namespace reports
