#include "devices/atomic_file.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <set>
#include <string>
#include <system_error>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace devices {

UniqueFd::~UniqueFd() {
  if (fd_ >= 0) ::close(fd_);
}

int UniqueFd::close() noexcept {
  const int result = ::close(fd_);
  fd_ = -1;
  return result;
}

namespace {

[[noreturn]] void throw_io_error(int err, std::string_view who, std::string_view action,
                                 std::string_view path) {
  throw std::system_error(
      err, std::generic_category(),
      std::string(who) + ": cannot " + std::string(action) + " '" + std::string(path) + "'");
}

// Makes the rename itself durable. Best effort: the rename is already atomic, and some file
// systems refuse fsync on a directory, so a failure here must not report a lost write.
void sync_directory(const std::filesystem::path& dir) {
  const UniqueFd fd(::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (fd.valid()) ::fsync(fd.get());
}

// The file a write to `given` replaces: a symbolic link is written through (its target is
// replaced and the link stays, as an editor or `cp` writes through one), a link to nothing is
// refused; and only a regular file is replaced: a rename over a device or a FIFO would put a file
// in its place (as root, over /dev/null). One over a directory fails by itself (EISDIR).
std::filesystem::path file_to_replace(const std::filesystem::path& given, std::string_view who) {
  std::filesystem::path file = given;
  std::error_code ec;
  if (std::filesystem::is_symlink(std::filesystem::symlink_status(given, ec))) {
    file = std::filesystem::canonical(given, ec);
    if (ec) throw_io_error(ec.value(), who, "write through the symbolic link", given.native());
  }
  struct stat st {};
  if (::stat(file.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISDIR(st.st_mode)) {
    throw_io_error(EINVAL, who, "replace the non-regular file", file.native());
  }
  return file;
}

// Writes `text` to a new temporary file beside `file` and returns its name; synced first when
// `sync` (a batch syncs its file system once instead). On failure nothing is left of it.
std::string write_temporary(const std::filesystem::path& file, std::string_view text, bool sync,
                            std::string_view who) {
  // A unique name, so two writers never share a temporary file; hidden, so a directory listing
  // does not show it meanwhile.
  std::string temporary =
      (file.parent_path() / ("." + file.filename().string() + ".XXXXXX")).string();
  // O_CLOEXEC: a child started meanwhile must not inherit the descriptor.
  UniqueFd fd(::mkostemp(temporary.data(), O_CLOEXEC));
  if (!fd.valid()) throw_io_error(errno, who, "create a temporary file for", file.native());
  try {
    // mkostemp makes the file private (0600); these files are for everyone who reads results.
    if (::fchmod(fd.get(), 0644) != 0) throw_io_error(errno, who, "set the mode of", temporary);
    while (!text.empty()) {
      // write() may stop short (signals, quotas), so loop until every byte is out.
      const ssize_t written = ::write(fd.get(), text.data(), text.size());
      if (written < 0) {
        if (errno == EINTR) continue;
        throw_io_error(errno, who, "write", temporary);
      }
      text.remove_prefix(static_cast<std::size_t>(written));
    }
    // Synced before the rename: otherwise a crash can leave the new name on an empty file.
    if (sync && ::fsync(fd.get()) != 0) throw_io_error(errno, who, "sync", temporary);
    if (fd.close() != 0) throw_io_error(errno, who, "close", temporary);
  } catch (...) {
    // errno is already in the exception; removing the partial file is all that is left to do.
    ::unlink(temporary.c_str());
    throw;
  }
  return temporary;
}

void rename_over(const std::string& temporary, const std::filesystem::path& file,
                 std::string_view who) {
  if (::rename(temporary.c_str(), file.c_str()) != 0) {
    const int err = errno;  // before building the message, which allocates
    ::unlink(temporary.c_str());
    throw_io_error(err, who, "rename '" + temporary + "' to", file.native());
  }
}

}  // namespace

void write_file_atomically(const std::filesystem::path& given, std::string_view text,
                           std::string_view who) {
  const std::filesystem::path file = file_to_replace(given, who);
  rename_over(write_temporary(file, text, true, who), file, who);
  sync_directory(file.parent_path());
}

void write_files_atomically(const std::vector<FileText>& files, std::string_view who) {
  std::vector<std::filesystem::path> targets;
  std::set<std::filesystem::path> dirs;
  for (const FileText& f : files) {
    targets.push_back(file_to_replace(f.file, who));
    dirs.insert(targets.back().parent_path());
  }
  std::vector<std::string> temporaries;
  temporaries.reserve(files.size());
  const auto remove_temporaries = [&](std::size_t from) {
    for (std::size_t i = from; i < temporaries.size(); ++i)
      ::unlink(temporaries[i].c_str());
  };
  try {
    for (std::size_t i = 0; i < files.size(); ++i)
      temporaries.push_back(write_temporary(targets[i], files[i].text, false, who));
    // One sync of each file system written to (syncfs(2): every file of it, these among them),
    // where a sync of each file would cost a disk flush per file.
    for (const std::filesystem::path& dir : dirs) {
      const UniqueFd fd(
          ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
      if (!fd.valid() || ::syncfs(fd.get()) != 0) throw_io_error(errno, who, "sync", dir.native());
    }
  } catch (...) {
    remove_temporaries(0);
    throw;
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    try {
      rename_over(temporaries[i], targets[i], who);
    } catch (...) {
      remove_temporaries(i + 1);
      throw;
    }
  }
  for (const std::filesystem::path& dir : dirs)
    sync_directory(dir);
}

}  // namespace devices
