#include "devices/text.hpp"

#include <algorithm>
#include <cstdint>
#include <cstdio>

#include "devices/input_error.hpp"

namespace devices {
namespace {

// The length of the well-formed UTF-8 sequence at the start of `text`, or 0 when it is not one.
// The ranges are RFC 3629's table: they exclude overlong forms, surrogates and > U+10FFFF.
std::size_t sequence_length(std::string_view text) {
  const auto byte = [&](std::size_t i) { return static_cast<std::uint8_t>(text[i]); };
  const std::uint8_t b0 = byte(0);
  if (b0 < 0x80) return 1;
  std::size_t length = 0;
  std::uint8_t lo = 0x80;  // the range of the second byte
  std::uint8_t hi = 0xBF;
  if (b0 >= 0xC2 && b0 <= 0xDF) {
    length = 2;
  } else if (b0 >= 0xE0 && b0 <= 0xEF) {
    length = 3;
    if (b0 == 0xE0) lo = 0xA0;  // no overlong 3-byte form
    if (b0 == 0xED) hi = 0x9F;  // no surrogate
  } else if (b0 >= 0xF0 && b0 <= 0xF4) {
    length = 4;
    if (b0 == 0xF0) lo = 0x90;  // no overlong 4-byte form
    if (b0 == 0xF4) hi = 0x8F;  // nothing above U+10FFFF
  } else {
    return 0;
  }
  if (text.size() < length || byte(1) < lo || byte(1) > hi) return 0;
  for (std::size_t i = 2; i < length; ++i) {
    if (byte(i) < 0x80 || byte(i) > 0xBF) return 0;
  }
  return length;
}

}  // namespace

std::optional<TextFault> find_text_fault(std::string_view text) {
  for (std::size_t i = 0; i < text.size();) {
    if (text[i] == '\0') return TextFault{i, "a NUL byte"};
    const std::size_t length = sequence_length(text.substr(i));
    if (length == 0) {
      char what[48];
      std::snprintf(what, sizeof what, "an invalid UTF-8 byte 0x%02x",
                    static_cast<unsigned>(static_cast<std::uint8_t>(text[i])));
      return TextFault{i, what};
    }
    i += length;
  }
  return std::nullopt;
}

std::string valid_utf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t length = sequence_length(text.substr(i));
    if (length == 0) {
      out += "\xEF\xBF\xBD";  // U+FFFD, one per bad byte
      ++i;
    } else {
      out.append(text, i, length);
      i += length;
    }
  }
  return out;
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  char escape[8];
  for (std::size_t i = 0; i < text.size();) {
    const auto b0 = static_cast<std::uint8_t>(text[i]);
    const std::size_t length = sequence_length(text.substr(i));
    if (length == 0) {
      std::snprintf(escape, sizeof escape, "\\x%02x", static_cast<unsigned>(b0));
      out += escape;
      ++i;
      continue;
    }
    const bool c1 = b0 == 0xC2 && static_cast<std::uint8_t>(text[i + 1]) <= 0x9F;
    if (b0 == '\\') {
      out += "\\\\";
    } else if (b0 == '\n') {
      out += "\\n";
    } else if (b0 == '\r') {
      out += "\\r";
    } else if (b0 == '\t') {
      out += "\\t";
    } else if (b0 < 0x20 || b0 == 0x7F) {
      std::snprintf(escape, sizeof escape, "\\x%02x", static_cast<unsigned>(b0));
      out += escape;
    } else if (c1) {
      std::snprintf(escape, sizeof escape, "\\u%04x",
                    static_cast<unsigned>(static_cast<std::uint8_t>(text[i + 1])));
      out += escape;
    } else {
      out.append(text, i, length);
    }
    i += length;
  }
  return out;
}

std::size_t character_count(std::string_view text) {
  // Every byte but a continuation byte (10xxxxxx) starts a character.
  return static_cast<std::size_t>(std::count_if(text.begin(), text.end(), [](char ch) {
    return (static_cast<std::uint8_t>(ch) & 0xC0) != 0x80;
  }));
}

std::string quoted_excerpt(std::string_view text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return "'" + printable(text) + "'";
  std::size_t cut = max_bytes;
  // Not inside a UTF-8 sequence: back to the lead byte of the one the cut would split (at most
  // three continuation bytes; more are not UTF-8, and printable() escapes them).
  for (int back = 0; back < 3 && cut > 0 && (static_cast<std::uint8_t>(text[cut]) & 0xC0) == 0x80;
       ++back)
    --cut;
  return "'" + printable(text.substr(0, cut)) + "...'";
}

std::optional<std::string> title_fault(std::string_view text) {
  if (text.empty()) return "is empty";
  if (const auto fault = find_text_fault(text)) {
    return "holds " + fault->what + " at byte offset " + std::to_string(fault->offset);
  }
  std::size_t characters = 0;
  for (std::size_t i = 0; i < text.size(); i += sequence_length(text.substr(i))) {
    const auto b0 = static_cast<std::uint8_t>(text[i]);
    // U+0080..U+009F (C1) are 0xC2 0x80..0x9F in UTF-8.
    const bool c1 = b0 == 0xC2 && static_cast<std::uint8_t>(text[i + 1]) <= 0x9F;
    if (b0 < 0x20 || b0 == 0x7F || c1) {
      return "holds a control character at byte offset " + std::to_string(i);
    }
    ++characters;
  }
  if (characters > max_title_length) {
    return "is " + std::to_string(characters) + " characters long, longer than " +
           std::to_string(max_title_length);
  }
  return std::nullopt;
}

std::optional<std::string> serial_fault(std::string_view text) {
  const bool plain = std::all_of(text.begin(), text.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.';
  });
  if (text.empty() || text.size() > max_serial_length || !plain) {
    return "is not a serial number (1 to " + std::to_string(max_serial_length) +
           " letters, digits, '-', '_' or '.')";
  }
  return std::nullopt;
}

std::optional<std::string_view> take_line(std::string_view& rest) {
  if (rest.empty()) return std::nullopt;
  const std::size_t end = rest.find_first_of("\r\n");
  const std::string_view line = rest.substr(0, end);
  std::size_t skip = end == std::string_view::npos ? rest.size() : end + 1;
  if (end != std::string_view::npos && rest[end] == '\r' && end + 1 < rest.size() &&
      rest[end + 1] == '\n') {
    ++skip;
  }
  rest.remove_prefix(skip);
  return line;
}

void check_text_file(std::string_view text, const std::string& file, std::size_t first_line,
                     std::size_t first_offset) {
  const auto fault = find_text_fault(text);
  if (!fault) return;
  // A line ends at LF, CRLF or a bare CR, as the CSV readers split them.
  std::size_t line = first_line;
  for (std::size_t i = 0; i < fault->offset; ++i) {
    line += text[i] == '\n' || (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n'));
  }
  throw InputError(file, "line " + std::to_string(line),
                   fault->what + " at byte offset " + std::to_string(first_offset + fault->offset) +
                       " (a text file must be UTF-8, with no NUL byte)");
}

}  // namespace devices
