#include "devices/text_file.hpp"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "devices/input_error.hpp"
#include "devices/text.hpp"

namespace devices {

const char* file_kind(unsigned int mode) noexcept {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

namespace {

[[noreturn]] void refuse_file(const std::string& name, const std::string& why) {
  throw InputError(name, "", why);
}

// O_NONBLOCK: opening a FIFO without a writer would otherwise wait for one, holding whoever
// asked (the daemon's API, a command) until then. It has no effect on a regular file's reads.
int open_without_blocking(const std::string& name) {
  const int fd = ::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) refuse_file(name, std::string("cannot be read: ") + std::strerror(errno));
  return fd;
}

// The size of the regular file open at `fd`; anything else is refused, naming what it is.
std::size_t regular_file_size(const UniqueFd& fd, const std::string& name) {
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) {
    refuse_file(name, std::string("cannot be read: ") + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode))
    refuse_file(name, std::string("is ") + file_kind(st.st_mode) + ", not a file");
  return static_cast<std::size_t>(st.st_size);
}

// One read(2) of at most `size` bytes into `out`, retried on EINTR; 0 at the end of the file.
std::size_t read_some(const UniqueFd& fd, const std::string& name, char* out, std::size_t size) {
  for (;;) {
    const ssize_t n = ::read(fd.get(), out, size);
    if (n >= 0) return static_cast<std::size_t>(n);
    if (errno != EINTR) refuse_file(name, std::string("cannot be read: ") + std::strerror(errno));
  }
}

/// The bytes a TextLineReader reads at a time: large enough that a read costs little per line.
constexpr std::size_t line_reader_chunk = std::size_t{64} << 10;

}  // namespace

std::string read_text_file(const std::filesystem::path& file, std::size_t max_bytes) {
  const std::string name = file.string();
  const UniqueFd fd(open_without_blocking(name));
  const std::size_t size = regular_file_size(fd, name);
  const std::string limit = "the limit of " + std::to_string(max_bytes) + " bytes";
  if (size > max_bytes) refuse_file(name, "is " + std::to_string(size) + " bytes, over " + limit);
  std::string text;
  char buffer[16384];
  while (const std::size_t n = read_some(fd, name, buffer, sizeof buffer)) {
    if (text.size() + n > max_bytes) refuse_file(name, "is longer than " + limit);
    text.append(buffer, n);
  }
  return text;
}

TextLineReader::TextLineReader(const std::filesystem::path& file, std::size_t max_line_bytes)
    : name_(file.string()), fd_(open_without_blocking(name_)), max_line_bytes_(max_line_bytes) {
  regular_file_size(fd_, name_);
}

bool TextLineReader::fill() {
  if (end_) return false;
  // Drop the lines already returned, so the buffer holds at most one line and a chunk.
  buffer_.erase(0, begin_);
  offset_ += begin_;
  begin_ = 0;
  const std::size_t held = buffer_.size();
  buffer_.resize(held + line_reader_chunk);
  const std::size_t n = read_some(fd_, name_, buffer_.data() + held, line_reader_chunk);
  buffer_.resize(held + n);
  end_ = n == 0;
  return !end_;
}

std::optional<std::string_view> TextLineReader::next() {
  std::size_t searched = begin_;  // no line end before this point of the buffer
  for (;;) {
    const std::size_t end = buffer_.find_first_of("\r\n", searched);
    // A CR last in the buffer may be the first half of a CRLF: it needs the next byte.
    const bool complete =
        end != std::string::npos && (buffer_[end] == '\n' || end + 1 < buffer_.size() || end_);
    if (complete || (end_ && begin_ < buffer_.size())) {
      const std::size_t stop = complete ? end : buffer_.size();
      const std::string_view line(buffer_.data() + begin_, stop - begin_);
      ++line_;
      if (line.size() > max_line_bytes_) {
        check_text_file(line.substr(0, max_line_bytes_), name_, line_, offset_ + begin_);
        throw InputError(name_, "line " + std::to_string(line_),
                         "longer than " + std::to_string(max_line_bytes_) + " bytes");
      }
      check_text_file(line, name_, line_, offset_ + begin_);
      std::size_t skip = stop - begin_ + (complete ? 1 : 0);
      if (complete && buffer_[end] == '\r' && end + 1 < buffer_.size() &&
          buffer_[end + 1] == '\n') {
        ++skip;
      }
      begin_ += skip;
      return line;
    }
    if (buffer_.size() - begin_ > max_line_bytes_) {
      // No line end within the limit: refused before more of it is read (a text fault first,
      // as the likelier reason: a file of NUL bytes has no line ends either).
      const std::string_view head(buffer_.data() + begin_, max_line_bytes_);
      check_text_file(head, name_, line_ + 1, offset_ + begin_);
      throw InputError(name_, "line " + std::to_string(line_ + 1),
                       "longer than " + std::to_string(max_line_bytes_) + " bytes");
    }
    searched = buffer_.size();
    const std::size_t kept = searched - begin_;
    if (!fill()) {
      if (begin_ == buffer_.size()) return std::nullopt;
    }
    searched = begin_ + kept;
    // A CR left last before the read is looked at again with the byte after it.
    if (searched > begin_ && buffer_[searched - 1] == '\r') --searched;
  }
}

}  // namespace devices
