#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

namespace devices {

/// Owns a POSIX file descriptor and closes it when it goes out of scope.
///
/// POSIX rather than iostreams because fsync needs the descriptor and errors must carry errno.
class UniqueFd {
 public:
  /// Takes ownership of `fd`; a negative value (a failed open) owns nothing.
  explicit UniqueFd(int fd) noexcept : fd_(fd) {}
  ~UniqueFd();
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;

  /// The descriptor, or a negative value when none is owned.
  int get() const noexcept { return fd_; }
  /// True when a descriptor is owned.
  bool valid() const noexcept { return fd_ >= 0; }
  /// Closes now, to see the error a deferred write may report; returns ::close's result.
  int close() noexcept;

 private:
  int fd_;
};

/// Replaces `file` with `text` so that a reader, or a crash, sees the old file or the new one,
/// never a torn one.
///
/// Writes a unique temporary file beside `file` (".NAME.XXXXXX", O_CLOEXEC, mode 0644), syncs
/// it, renames it over `file` and then syncs the directory (best effort). On failure the
/// temporary file is removed and `file` is left as it was. A symbolic link is written through:
/// the file it names is replaced the same way, beside itself, and the link stays; a link to
/// nothing, and a `file` that is there but not a regular file (a device, a FIFO, a socket; a
/// directory fails the rename), are refused.
/// \param who  the operation to blame in the message, e.g. "write_report"
/// \throws std::system_error with the errno and the what() "WHO: cannot ACTION 'PATH': REASON".
void write_file_atomically(const std::filesystem::path& file, std::string_view text,
                           std::string_view who);

/// One file of a batch and its new text.
struct FileText {
  std::filesystem::path file;
  std::string_view text;
};

/// Replaces each file as write_file_atomically does, with one sync of their file system for all
/// (syncfs(2)) instead of one for each, for the many files of one report: each file is its old or
/// its new text, never torn; on failure no temporary file is left, and the files not yet renamed
/// are as they were.
void write_files_atomically(const std::vector<FileText>& files, std::string_view who);

}  // namespace devices
