#pragma once

#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "devices/can/transport.hpp"

/// Recordings of CAN traffic in the text format of `candump -l` (can-utils): one frame a line,
/// `(SECONDS.MICROS) IFACE ID#DATA` for classic frames and `ID##FLAGS DATA` for CAN FD,
/// readable by can-utils' canplayer and python-can's log reader (docs/can-protocol.md).
namespace devices::can {

/// One frame in candump's notation, without the time stamp and interface: `123#DEADBEEF`,
/// `12345678#00` (extended), `123##1DEADBEEF` (FD with its flags nibble).
std::string format_frame(const Frame& frame);

/// Appends frames to a candump log. The file is created (or truncated) on construction; finish()
/// flushes and fsyncs it, and every recording of a trial ends with finish(): what it wrote then
/// survives a crash or a power cut. Not thread-safe.
class CandumpWriter {
 public:
  /// \throws std::system_error when the file cannot be created.
  CandumpWriter(const std::filesystem::path& file, std::string interface_name = "can0");
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;

  /// Writes one frame, stamped with its timestamp_ns (buffered).
  void write(const Frame& frame);

  /// Flushes and fsyncs: everything written so far is on disk when this returns.
  /// \throws std::system_error on an I/O error.
  void finish();

  /// Frames written so far.
  std::size_t frames() const { return frames_; }

 private:
  std::filesystem::path file_;
  std::string interface_;
  std::string line_;  // the line being written, kept so that a frame allocates nothing
  std::FILE* out_ = nullptr;
  std::size_t frames_ = 0;
};

/// Parses one candump line (`(TS) IFACE FRAME`) into a frame. Returns false with a reason for a
/// line that is not one; a blank line is not a frame either.
bool parse_candump_line(std::string_view line, Frame& frame, std::string& reason);

/// Reads a candump log frame by frame, in the memory of one line whatever its length
/// (devices::TextLineReader: regular files only, each line checked as text), and gives each
/// frame to `on_frame` in file order; blank lines are skipped. Returns the number of frames.
/// \throws InputError naming the file and line of the first line that is not a valid frame (a
/// log that cannot be trusted is refused, never read around), or the file when it is not a
/// readable regular file or holds no frame.
std::size_t read_candump(const std::filesystem::path& file,
                         const std::function<void(const Frame&)>& on_frame);

/// Reads a whole candump log into memory, as above.
std::vector<Frame> read_candump(const std::filesystem::path& file);

}  // namespace devices::can
