#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>

#include "alignment/units.hpp"

/// Numbers, names and text escapes that more than one part of the report shares (the model,
/// report.md, report.csv, report.json and the re-alignment's report).
namespace reports {

/// A value a row does not have (no alignment with its set): an empty cell, null in JSON.
inline constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// Bias [m/s^2 per deg C^i] in micro-g per deg C^i, the unit of accelerometer specifications.
inline double to_ug(double bias_mps2) {
  return bias_mps2 / (1e-6 * alignment::g0);
}

/// "x", "y" or "z" for a body axis index.
std::string axis_name(std::size_t axis);

/// Shortest text that reads back as the same double; empty for NaN (a cell with no value).
std::string exact(double value);

/// Three decimals, as the paper prints its headings and precisions (rounded to nearest); empty
/// for NaN.
std::string fixed3(double value);

/// Text from the store as Markdown that shows as itself: the punctuation that could start
/// Markdown or HTML backslash-escaped, a line end as a space, and bytes that are not UTF-8 (text
/// stored before it was checked) as U+FFFD, so the report is valid UTF-8 whatever the store holds.
std::string md_cell(std::string_view text);

/// A campaign's stored software version as a report shows it: as stored, or "unknown (...)"
/// when it is empty (a store written before schema version 6).
std::string software_version_text(std::string_view stored);

/// Appends one cell to a Markdown table row: " text |", or " |" for an empty cell.
void append_cell(std::string& row, std::string_view text);

/// A CSV field quoted as RFC 4180 asks when it holds a separator, a quote or a line end; bytes
/// that are not UTF-8 (stored before input was checked) as U+FFFD.
std::string csv_field(std::string_view raw);

}  // namespace reports
