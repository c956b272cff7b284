#include "procedures/store/runner_lock.hpp"

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "devices/text.hpp"
#include "procedures/store/sqlite.hpp"

namespace procedures {
namespace {

namespace fs = std::filesystem;

// The holder's line as the lock file holds it, read by one who was refused (bounded: the file is
// anyone's to write while unlocked).
std::string holder_of(int fd) {
  char text[256];
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  if (n <= 0) return "";
  std::string line(text, static_cast<std::size_t>(n));
  if (const std::size_t end = line.find('\n'); end != std::string::npos) line.resize(end);
  return line;
}

}  // namespace

fs::path RunnerLock::file_of(const fs::path& store_file) {
  // Resolved, so that a store reached through a symbolic link and by its own path has one lock.
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(store_file, ec);
  if (ec) resolved = fs::absolute(store_file);
  resolved += ".lock";
  return resolved;
}

RunnerLock::RunnerLock(const fs::path& store_file)
    // O_NOFOLLOW: the lock file is written, so a link planted in its place must not redirect it.
    : fd_(::open(file_of(store_file).c_str(),
                 O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644)) {
  const fs::path file = file_of(store_file);
  if (!fd_.valid()) {
    throw std::runtime_error(file.string() +
                             ": cannot open the store's lock file: " + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(fd_.get(), &st) != 0 || !S_ISREG(st.st_mode)) {
    throw std::runtime_error(file.string() + ": the store's lock file is not a regular file");
  }
  if (::flock(fd_.get(), LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    if (err != EWOULDBLOCK) {
      throw std::runtime_error(file.string() + ": cannot lock the store: " + std::strerror(err));
    }
    const std::string holder = holder_of(fd_.get());
    throw StoreBusy(
        store_file.string() + ": the store is in use by another campaign runner (" +
        (holder.empty() ? std::string("one starting now") : devices::printable(holder)) +
        ", lock " + file.string() + "): one runner at a time owns a store");
  }
  const std::string holder = "pid " + std::to_string(::getpid()) + " (" +
                             program_invocation_short_name + ") since " + store::utc_now() + "\n";
  // Best effort: the lock is what excludes; the line only names who holds it.
  if (::ftruncate(fd_.get(), 0) == 0) {
    [[maybe_unused]] const ssize_t written = ::pwrite(fd_.get(), holder.data(), holder.size(), 0);
  }
}

RunnerLock::~RunnerLock() {
  // Emptied, so that no one reads a holder that is gone; the lock goes with the descriptor.
  if (fd_.valid() && ::ftruncate(fd_.get(), 0) != 0) return;
}

}  // namespace procedures
