#include "reports/format.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <iterator>

#include "devices/text.hpp"

namespace reports {

std::string exact(double value) {
  if (std::isnan(value)) return {};
  // 32 chars hold the longest shortest-form double ("-2.2250738585072014e-308" has 24).
  char buffer[32];
  const auto result = std::to_chars(std::begin(buffer), std::end(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string fixed3(double value) {
  if (std::isnan(value)) return {};
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3f", value);
  return buffer;
}

std::string md_cell(std::string_view text) {
  std::string cell;
  // A '|' would end a table cell and a line end the row; '<' could start raw HTML, '[', ']' and
  // '!' a link or an image that loads from the network, '&' an entity, and '\\', '`', '*', '_'
  // and '~' would change how the rest reads (CommonMark escapes any ASCII punctuation).
  for (const char c : devices::valid_utf8(text)) {
    if (std::string_view("|<>[]!&\\`*_~").find(c) != std::string_view::npos) {
      cell += '\\';
      cell += c;
    } else if (c == '\n' || c == '\r') {
      cell += ' ';
    } else {
      cell += c;
    }
  }
  return cell;
}

std::string software_version_text(std::string_view stored) {
  if (!stored.empty()) return std::string(stored);
  return "unknown (not recorded: stores before schema version 6 have none)";
}

void append_cell(std::string& row, std::string_view text) {
  if (!text.empty()) row.append(" ").append(md_cell(text));
  row += " |";
}

std::string csv_field(std::string_view raw) {
  std::string text = devices::valid_utf8(raw);
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string field = "\"";
  for (const char c : text) {
    if (c == '"') field += '"';
    field += c;
  }
  field += '"';
  return field;
}

std::string axis_name(std::size_t axis) {
  constexpr const char* names[3] = {"x", "y", "z"};
  return axis < 3 ? names[axis] : "axis " + std::to_string(axis);
}

}  // namespace reports
