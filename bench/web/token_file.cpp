#include "bench/web/token_file.hpp"

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <system_error>

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include "devices/config/yaml_node.hpp"

namespace bench::web {
namespace {

namespace fs = std::filesystem;

// A tokens' file is two lines; anything much longer is not one.
constexpr std::size_t max_token_file_bytes = 4096;

// 24 random bytes (192 bits) from the kernel's generator, as 48 hex digits: a cookie carries
// them as they are, and no one guesses them.
std::string random_token() {
  std::array<unsigned char, 24> bytes{};
  std::size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t n = ::getrandom(bytes.data() + got, bytes.size() - got, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::system_error(errno, std::generic_category(), "getrandom");
    got += static_cast<std::size_t>(n);
  }
  static constexpr char digits[] = "0123456789abcdef";
  std::string token;
  for (const unsigned char b : bytes) {
    token += digits[b >> 4];
    token += digits[b & 0xF];
  }
  return token;
}

struct Descriptor {
  int fd;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

[[noreturn]] void refuse(const fs::path& file, const std::string& why) {
  throw std::runtime_error(file.string() + ": " + why);
}

// Reads an existing tokens' file, opened without following a link and checked on what was opened
// (no race between the check and the read).
void read_token_file(const fs::path& file, WebConfig& config) {
  const Descriptor in{::open(file.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC)};
  if (in.fd < 0) {
    if (errno == ELOOP) refuse(file, "is a symbolic link; the tokens' file must be a file");
    refuse(file, std::string("cannot be read: ") + std::strerror(errno));
  }
  struct stat st {};
  if (::fstat(in.fd, &st) != 0)
    refuse(file, std::string("cannot be read: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) refuse(file, "is not a regular file");
  if (st.st_uid != ::geteuid()) {
    refuse(file, "belongs to another user (uid " + std::to_string(st.st_uid) +
                     "), who could set the console's tokens");
  }
  if ((st.st_mode & (S_IWGRP | S_IRWXO)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    refuse(file, std::string("has mode ") + mode +
                     ": the tokens' file must be readable by its owner and group only, and "
                     "writable by its owner only (chmod 0640 or 0600)");
  }
  if (st.st_size > static_cast<off_t>(max_token_file_bytes)) {
    refuse(file,
           "is longer than a tokens' file (" + std::to_string(max_token_file_bytes) + " bytes)");
  }
  std::string text(max_token_file_bytes, '\0');
  std::size_t got = 0;
  for (ssize_t n = 0; got < text.size(); got += static_cast<std::size_t>(n)) {
    n = ::read(in.fd, text.data() + got, text.size() - got);
    if (n < 0 && errno == EINTR) {
      n = 0;
      continue;
    }
    if (n < 0) refuse(file, std::string("cannot be read: ") + std::strerror(errno));
    if (n == 0) break;
  }
  text.resize(got);
  const devices::config::YamlNode root = devices::config::parse_yaml(file.string(), text);
  root.allow_only({"viewer_token", "operator_token"});
  read_tokens(root, config);
  if (config.viewer_token.empty()) root.fail("no viewer_token and operator_token");
}

// Makes the file with new tokens; false when another start made it first.
bool create_token_file(const fs::path& file, std::optional<gid_t> group, WebConfig& config) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  const Descriptor out{
      ::open(file.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600)};
  if (out.fd < 0 && errno == EEXIST) return false;
  if (out.fd < 0) refuse(file, std::string("cannot be made: ") + std::strerror(errno));
  // The daemons' group reads it (as it may use their sockets); without that group, the owner only.
  if (group && ::fchown(out.fd, static_cast<uid_t>(-1), *group) == 0) ::fchmod(out.fd, 0640);
  config.viewer_token = random_token();
  config.operator_token = random_token();
  const std::string text =
      "# bench web's tokens (docs/web-console.md \"Access\"), made at its first start.\n"
      "viewer_token: " +
      config.viewer_token + "\noperator_token: " + config.operator_token + "\n";
  const bool written =
      ::write(out.fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) &&
      ::fsync(out.fd) == 0;
  if (!written) {
    const std::string why = std::strerror(errno);
    ::unlink(file.c_str());
    refuse(file, "cannot be written: " + why);
  }
  return true;
}

}  // namespace

std::optional<gid_t> socket_group(const std::vector<BenchLink>& benches) {
  std::optional<gid_t> group;
  for (const BenchLink& b : benches) {
    struct stat st {};
    if (!b.daemon.tcp.empty() || ::stat(b.daemon.socket.c_str(), &st) != 0) return std::nullopt;
    // A group that cannot write to the socket cannot use it, and gets no token either.
    if ((st.st_mode & S_IWGRP) == 0) return std::nullopt;
    if (group && *group != st.st_gid) return std::nullopt;
    group = st.st_gid;
  }
  return group;
}

TokenFile load_token_file(WebConfig& config, std::optional<gid_t> group) {
  TokenFile t{config.token_file, false};
  t.created = create_token_file(t.file, group, config);
  if (!t.created) read_token_file(t.file, config);
  return t;
}

}  // namespace bench::web
