#include "devices/text_file.hpp"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "devices/atomic_file.hpp"
#include "devices/input_error.hpp"

namespace devices {

const char* file_kind(unsigned int mode) noexcept {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string read_text_file(const std::filesystem::path& file, std::size_t max_bytes) {
  const std::string name = file.string();
  const auto refuse = [&](const std::string& why) { throw InputError(name, "", why); };
  // O_NONBLOCK: opening a FIFO without a writer would otherwise wait for one, holding whoever
  // asked (the daemon's API) until then. It has no effect on a regular file's reads.
  const UniqueFd fd(::open(name.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (!fd.valid()) refuse(std::string("cannot be read: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) refuse(std::string("cannot be read: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) refuse(std::string("is ") + file_kind(st.st_mode) + ", not a file");
  const std::string limit = "the limit of " + std::to_string(max_bytes) + " bytes";
  if (static_cast<std::size_t>(st.st_size) > max_bytes) {
    refuse("is " + std::to_string(st.st_size) + " bytes, over " + limit);
  }
  std::string text;
  char buffer[16384];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) refuse(std::string("cannot be read: ") + std::strerror(errno));
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes) refuse("is longer than " + limit);
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

}  // namespace devices
