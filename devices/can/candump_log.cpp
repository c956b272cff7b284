#include "devices/can/candump_log.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <limits>
#include <string_view>
#include <system_error>

#include <unistd.h>

#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace devices::can {
namespace {

constexpr char hex_digits[] = "0123456789ABCDEF";

std::system_error io_error(const std::filesystem::path& file, const char* what) {
  return {errno, std::generic_category(), std::string(what) + " '" + file.string() + "'"};
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// Valid CAN FD payload lengths (ISO 11898-1: 0-8, 12, 16, 20, 24, 32, 48, 64).
bool valid_fd_length(std::size_t n) {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

// The longest frame notation: 8 identifier digits, "##", the flags digit, 64 bytes in hex.
constexpr std::size_t max_frame_chars = 8 + 2 + 1 + 2 * CANFD_MAX_DLEN;

// Writes the notation of format_frame() at `out` (room for max_frame_chars) and returns its end.
char* put_frame(char* out, const Frame& f) {
  const bool extended = (f.raw.can_id & CAN_EFF_FLAG) != 0;
  const canid_t id = f.id();
  const int digits = extended ? 8 : 3;
  for (int i = digits - 1; i >= 0; --i)
    *out++ = hex_digits[(id >> (4 * i)) & 0xF];
  *out++ = '#';
  if (f.fd) {
    *out++ = '#';
    *out++ = hex_digits[f.raw.flags & 0xF];
  }
  for (std::size_t i = 0; i < f.raw.len; ++i) {
    *out++ = hex_digits[f.raw.data[i] >> 4];
    *out++ = hex_digits[f.raw.data[i] & 0xF];
  }
  return out;
}

// printf's "%0*lld": at least `width` characters, the sign first, zeros after it.
char* put_zero_padded(char* out, long long v, int width) {
  char digits[24];
  const unsigned long long magnitude =
      v < 0 ? 0ULL - static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v);
  const auto end = std::to_chars(digits, digits + sizeof digits, magnitude).ptr;
  const auto n = static_cast<int>(end - digits);
  if (v < 0) {
    *out++ = '-';
    --width;
  }
  for (int i = n; i < width; ++i)
    *out++ = '0';
  return std::copy(digits, end, out);
}

}  // namespace

std::string format_frame(const Frame& f) {
  char text[max_frame_chars];
  return {text, put_frame(text, f)};
}

CandumpWriter::CandumpWriter(const std::filesystem::path& file, std::string interface_name)
    : file_(file), interface_(std::move(interface_name)) {
  out_ = std::fopen(file.c_str(), "w");
  if (out_ == nullptr) throw io_error(file, "cannot create the CAN log");
  // A trial's log is tens of megabytes: whole-buffer writes of 1 MiB instead of 4 KiB ones.
  std::setvbuf(out_, nullptr, _IOFBF, std::size_t{1} << 20);
}

CandumpWriter::~CandumpWriter() {
  if (out_ != nullptr) std::fclose(out_);
}

// The line candump -l prints, "(%010lld.%06lld) %s %s\n", composed without printf: a recording
// is a line per frame, and printf's parsing of the format cost more than the rest of the line.
void CandumpWriter::write(const Frame& frame) {
  const std::int64_t ns = frame.timestamp_ns;
  // '(' seconds (int64 nanoseconds: at most 11 characters with a sign) '.' micros (at most 7)
  // ") "
  char stamp[24];
  char* p = stamp;
  *p++ = '(';
  p = put_zero_padded(p, ns / 1000000000, 10);
  *p++ = '.';
  p = put_zero_padded(p, (ns % 1000000000) / 1000, 6);
  *p++ = ')';
  *p++ = ' ';
  char text[max_frame_chars];
  line_.assign(stamp, p);
  line_ += interface_;
  line_ += ' ';
  line_.append(text, put_frame(text, frame));
  line_ += '\n';
  std::fwrite(line_.data(), 1, line_.size(), out_);
  ++frames_;
}

void CandumpWriter::finish() {
  if (std::fflush(out_) != 0 || ::fsync(::fileno(out_)) != 0) {
    throw io_error(file_, "cannot write the CAN log");
  }
}

bool parse_candump_line(std::string_view line, Frame& frame, std::string& reason) {
  frame = Frame{};
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  // (SECONDS.MICROS)
  const auto close = line.find(')');
  if (line.empty() || line.front() != '(' || close == std::string_view::npos) {
    reason = "expected '(SECONDS.MICROS) IFACE FRAME'";
    return false;
  }
  const std::string_view stamp = line.substr(1, close - 1);
  const auto dot = stamp.find('.');
  long long sec = 0;
  long long usec = 0;
  const bool stamp_ok =
      dot != std::string_view::npos && dot > 0 && stamp.size() - dot - 1 == 6 &&
      std::from_chars(stamp.data(), stamp.data() + dot, sec).ec == std::errc{} &&
      std::from_chars(stamp.data() + dot + 1, stamp.data() + stamp.size(), usec).ptr ==
          stamp.data() + stamp.size();
  if (!stamp_ok || sec < 0 || usec < 0) {
    reason = "bad time stamp " + quoted_excerpt(stamp);
    return false;
  }
  // Frames carry nanoseconds in an int64, which end in 2262: a later stamp would overflow.
  if (sec >= std::numeric_limits<std::int64_t>::max() / 1000000000) {
    reason = "time stamp " + quoted_excerpt(stamp) + " out of range (after the year 2262)";
    return false;
  }
  frame.timestamp_ns = sec * 1000000000 + usec * 1000;
  // IFACE FRAME
  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest.front() != ' ') {
    reason = "expected a space after the time stamp";
    return false;
  }
  rest.remove_prefix(1);
  const auto space = rest.find(' ');
  if (space == 0 || space == std::string_view::npos) {
    reason = "expected 'IFACE FRAME' after the time stamp";
    return false;
  }
  std::string_view text = rest.substr(space + 1);
  const auto hash = text.find('#');
  if (hash != 3 && hash != 8) {
    reason = "the identifier must be 3 (standard) or 8 (extended) hex digits";
    return false;
  }
  canid_t id = 0;
  for (std::size_t i = 0; i < hash; ++i) {
    const int v = hex_value(text[i]);
    if (v < 0) {
      reason = "bad identifier " + quoted_excerpt(text.substr(0, hash));
      return false;
    }
    id = (id << 4) | static_cast<canid_t>(v);
  }
  if ((hash == 3 && id > CAN_SFF_MASK) || (hash == 8 && id > CAN_EFF_MASK)) {
    reason = "identifier out of range";
    return false;
  }
  frame.raw.can_id = hash == 8 ? (id | CAN_EFF_FLAG) : id;
  std::string_view data = text.substr(hash + 1);
  if (!data.empty() && data.front() == '#') {
    frame.fd = true;
    if (data.size() < 2 || hex_value(data[1]) < 0) {
      reason = "a CAN FD frame needs its flags digit after '##'";
      return false;
    }
    frame.raw.flags = static_cast<std::uint8_t>(hex_value(data[1]));
    data.remove_prefix(2);
  } else if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    reason = "remote frames are not IMU data";
    return false;
  }
  const std::size_t max = frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
  if (data.size() % 2 != 0 || data.size() / 2 > max ||
      (frame.fd && !valid_fd_length(data.size() / 2))) {
    reason = "bad payload length (" + std::to_string(data.size()) + " hex digits)";
    return false;
  }
  for (std::size_t i = 0; i < data.size() / 2; ++i) {
    const int hi = hex_value(data[2 * i]);
    const int lo = hex_value(data[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      reason = "bad payload byte " + quoted_excerpt(data.substr(2 * i, 2));
      return false;
    }
    frame.raw.data[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  frame.raw.len = static_cast<std::uint8_t>(data.size() / 2);
  return true;
}

std::size_t read_candump(const std::filesystem::path& file,
                         const std::function<void(const Frame&)>& on_frame) {
  devices::TextLineReader lines(file);
  std::string reason;
  std::size_t frames = 0;
  while (const auto line = lines.next()) {
    if (line->empty()) continue;
    Frame f;
    if (!parse_candump_line(*line, f, reason)) {
      throw InputError(file.string(), "line " + std::to_string(lines.line_number()), reason);
    }
    ++frames;
    on_frame(f);
  }
  if (frames == 0) throw InputError(file.string(), "", "the CAN log holds no frames");
  return frames;
}

std::vector<Frame> read_candump(const std::filesystem::path& file) {
  std::vector<Frame> frames;
  read_candump(file, [&](const Frame& f) { frames.push_back(f); });
  return frames;
}

}  // namespace devices::can
