#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "devices/atomic_file.hpp"

/// Reading a text file in one place, with the same guards everywhere: a config-like file (a
/// bench config, a device profile, a campaign, its includes, a coefficients file, the daemon's
/// config) whole, and a recording (a sample CSV, a candump log) line by line in bounded memory.
namespace devices {

/// The most one config-like file may hold [bytes]. The largest file the project ships is under
/// 2 KiB; a megabyte is far beyond any hand-written config and small enough to hold in memory.
constexpr std::size_t max_text_file_bytes = std::size_t{1} << 20;

/// What a file of stat()'s `mode` is when it is not a regular file, for a refusal: "a
/// directory", "a FIFO (named pipe)", "a character device", "a block device", "a socket".
const char* file_kind(unsigned int mode) noexcept;

/// The whole text of `file`, read without blocking on what is not a regular file.
///
/// Refuses at once, naming the path and what it is, anything but a regular file (a FIFO, a
/// device such as /dev/zero, a directory, a socket), and a file longer than `max_bytes` (also
/// one that grows past it while it is read, as /proc files report no size).
/// \throws InputError(file, "", reason); the reason never holds any of the file's content.
std::string read_text_file(const std::filesystem::path& file,
                           std::size_t max_bytes = max_text_file_bytes);

/// The longest line a TextLineReader takes [bytes]: a recording's lines are under 200 bytes (a
/// sample CSV row, a CAN FD frame in candump's notation), a results CSV's under 1 KiB.
constexpr std::size_t max_text_line_bytes = std::size_t{64} << 10;

/// A text file read line by line, as take_line() splits lines (LF, CRLF or a bare CR), holding
/// at most a chunk and one line in memory whatever the file's length: a recording of a week
/// reads in the memory of one of a minute.
///
/// The same guards as read_text_file: anything but a regular file is refused at once (opened
/// without blocking), and so is a line longer than `max_line_bytes` (a file of NUL bytes, a
/// device's endless output behind a regular name). Each line is checked as text before it is
/// returned (check_text_file's UTF-8 and NUL check, its fault named by line and byte offset in
/// the file), so that no message about it can quote bytes that are not text. Not thread-safe.
class TextLineReader {
 public:
  /// Opens `file`. \throws InputError(file, "", reason) for what is not a readable regular file.
  explicit TextLineReader(const std::filesystem::path& file,
                          std::size_t max_line_bytes = max_text_line_bytes);

  /// The next line without its end, valid until the next call; none at the end of the file.
  /// \throws InputError(file, "line N", reason) for a line that is too long or not text, and
  /// InputError(file, "", reason) for a read error.
  std::optional<std::string_view> next();

  /// The number of the line next() returned last, from 1 (0 before the first).
  std::size_t line_number() const noexcept { return line_; }
  /// The file's name as given, for messages.
  const std::string& name() const noexcept { return name_; }

 private:
  // Reads the next chunk onto the buffer; false at the end of the file.
  bool fill();

  std::string name_;
  UniqueFd fd_;
  std::size_t max_line_bytes_;
  std::string buffer_;      // unread bytes from buffer_[begin_] on
  std::size_t begin_ = 0;   // where the next line starts in buffer_
  std::size_t offset_ = 0;  // the byte offset in the file of buffer_[0]
  std::size_t line_ = 0;
  bool end_ = false;  // the file has no more bytes
};

}  // namespace devices
