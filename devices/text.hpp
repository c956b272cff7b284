#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

/// The one check of text where it enters (files, API requests, names) and the one repair of text
/// on its way out (replies, reports): well-formed UTF-8 (RFC 3629) and no NUL byte.
namespace devices {

/// The first fault of a text: where it is and what it is.
struct TextFault {
  std::size_t offset = 0;  ///< byte offset of the first bad byte, from 0
  std::string what;        ///< e.g. "an invalid UTF-8 byte 0xe9" or "a NUL byte"
};

/// The first byte of `text` that is not part of well-formed UTF-8, or a NUL byte; none for good
/// text. Overlong forms, surrogates (U+D800..U+DFFF) and code points above U+10FFFF are faults.
std::optional<TextFault> find_text_fault(std::string_view text);

/// `text` with each ill-formed UTF-8 sequence replaced by U+FFFD: what a reply or a report shows
/// of text that was stored before it was checked. NUL bytes are kept (JSON escapes them).
std::string valid_utf8(std::string_view text);

/// `text` as one safe line for a log or a terminal: each control character (C0, DEL, C1) as an
/// escape (`\n`, `\r`, `\t`, `\\`, else `\xNN` or `\u00NN`), each ill-formed UTF-8 byte as
/// `\xNN`; other characters as they are. What a log line or a printed field shows of text it
/// did not write itself (a submitted path, a serial, a request), so that it cannot forge a line
/// or send an escape sequence to the reader's terminal.
std::string printable(std::string_view text);

/// The number of characters (code points) of well-formed UTF-8 `text`: what a limit on a name's
/// or a token's length counts.
std::size_t character_count(std::string_view text);

/// The longest part of a field a message quotes [bytes]: enough to recognise it.
inline constexpr std::size_t max_excerpt_bytes = 40;

/// A field of foreign text as a message quotes it: in single quotes, printable(), cut after at
/// most `max_bytes` of it (at a character's boundary, "..." marking the cut), so that a garbage
/// file cannot flood a log line or write to the terminal through it.
std::string quoted_excerpt(std::string_view text, std::size_t max_bytes = max_excerpt_bytes);

/// The longest title (a report table's, a results CSV's series) [characters, i.e. code points]:
/// a heading that fits a printed page's width.
inline constexpr std::size_t max_title_length = 100;

/// Why `text` is not a title, or none: a title is 1 to max_title_length characters of UTF-8 with
/// no control character (C0, DEL or C1: a tab or a line end would break the report's tables).
std::optional<std::string> title_fault(std::string_view text);

/// The longest IMU serial number [bytes].
inline constexpr std::size_t max_serial_length = 64;

/// Why `text` is not an IMU serial number, or none: a serial is 1 to max_serial_length ASCII
/// letters, digits, '-', '_' or '.'. The one check of a serial wherever one enters (the bench
/// config, a coefficients file, the store, a command's option): it keys stored coefficients and
/// is printed on terminals and in reports, so it cannot hold a control character or a space.
std::optional<std::string> serial_fault(std::string_view text);

/// Takes the next line off the front of `rest`, without its end: LF, CRLF or a bare CR (the line
/// ends of every system a spreadsheet may have saved on). None when `rest` is empty.
std::optional<std::string_view> take_line(std::string_view& rest);

/// Refuses the contents of a text file with a fault.
/// \throws InputError(file, "line N", "WHAT at byte offset K ...") naming the fault's line, with
/// lines counted as take_line() splits them. A part of a file read in pieces gives the line and
/// the byte offset in the file it starts at (`first_line`, `first_offset`).
void check_text_file(std::string_view text, const std::string& file, std::size_t first_line = 1,
                     std::size_t first_offset = 0);

}  // namespace devices
