#include "bench/daemon/daemon_config.hpp"

#include <algorithm>
#include <cctype>

#include <arpa/inet.h>
#include <sys/resource.h>
#include <sys/select.h>

#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"

namespace bench::daemon {
namespace {

namespace fs = std::filesystem;
using devices::config::YamlNode;

// A token shorter than this is guessed in reach of a local attacker's loop.
constexpr std::size_t min_token_characters = 16;

fs::path path_of(const YamlNode& n, const fs::path& dir) {
  const std::string text = n.as_string();
  if (text.empty()) n.fail("an empty path");
  return (dir / text).lexically_normal();
}

}  // namespace

std::string token_of(const YamlNode& node) {
  std::string token = node.as_string();
  // Bytes of 0x80 and above are UTF-8 letters; the rest must be printable ASCII.
  const auto blank = std::count_if(token.begin(), token.end(), [](char ch) {
    const auto byte = static_cast<unsigned char>(ch);
    return byte < 0x80 && std::isgraph(byte) == 0;
  });
  const std::size_t characters = devices::character_count(token);
  if (blank > 0 || characters < min_token_characters) {
    node.fail("a token needs " + std::to_string(min_token_characters) +
              " characters at least and no blank or control character (this one has " +
              std::to_string(characters) + ", " + std::to_string(blank) +
              " of them blank or control)");
  }
  return token;
}

std::size_t raise_descriptor_limit() {
  rlimit limit{};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) return FD_SETSIZE;
  const rlim_t wanted = std::min<rlim_t>(limit.rlim_max, FD_SETSIZE);
  if (limit.rlim_cur != wanted) {
    rlimit raised = limit;
    raised.rlim_cur = wanted;
    if (::setrlimit(RLIMIT_NOFILE, &raised) == 0) limit = raised;
  }
  return static_cast<std::size_t>(std::min<rlim_t>(limit.rlim_cur, FD_SETSIZE));
}

DaemonConfig load_daemon_config(const fs::path& file, std::size_t descriptor_limit) {
  const YamlNode root = devices::config::load_yaml_file(file);
  root.allow_only({"bench", "data_dir", "socket", "tcp", "log", "time_scale", "suspend", "notify",
                   "max_request_bytes", "max_connections", "reserved_connections",
                   "max_connections_per_peer", "idle_timeout_s", "line_timeout_s"});
  const fs::path dir = fs::absolute(file).parent_path();
  DaemonConfig c;
  c.file = file;
  c.bench = path_of(root["bench"], dir);
  if (!fs::exists(c.bench)) root["bench"].fail("no bench config " + c.bench.string());
  c.data_dir = path_of(root["data_dir"], dir);
  c.socket = root.has("socket") ? path_of(root["socket"], dir) : c.data_dir / "benchd.sock";
  // sun_path holds 107 characters and the terminating zero.
  if (c.socket.string().size() > 107) {
    root["socket"].fail("the socket path is longer than a Unix socket allows (107)");
  }
  if (const auto tcp = root.optional("tcp")) {
    tcp->allow_only({"address", "port", "token"});
    TcpConfig t;
    if (tcp->has("address")) t.address = (*tcp)["address"].as_string();
    in_addr v4{};
    in6_addr v6{};
    if (t.address != "localhost" && ::inet_pton(AF_INET, t.address.c_str(), &v4) != 1 &&
        ::inet_pton(AF_INET6, t.address.c_str(), &v6) != 1) {
      (*tcp)["address"].fail("'" + t.address + "' is not an IP address");
    }
    t.port = static_cast<std::uint16_t>((*tcp)["port"].as_int(0, 65535));
    // Loopback too: any local user can reach a loopback port, which would bypass the Unix
    // socket's 0660.
    if (!tcp->has("token")) {
      tcp->fail(
          "a TCP listener needs a token (loopback too: any local user could steer the "
          "bench)");
    }
    t.token = token_of((*tcp)["token"]);
    c.tcp = t;
  }
  c.log.file = c.data_dir / "benchd.log";
  if (const auto log = root.optional("log")) {
    log->allow_only({"file", "max_size_mb", "files"});
    if (log->has("file")) c.log.file = path_of((*log)["file"], dir);
    if (log->has("max_size_mb")) {
      c.log.max_bytes = static_cast<std::size_t>((*log)["max_size_mb"].as_int(1, 1024)) << 20;
    }
    if (log->has("files")) c.log.files = static_cast<std::size_t>((*log)["files"].as_int(1, 100));
  }
  if (root.has("time_scale")) c.time_scale = root["time_scale"].as_double(0.0, 1e5);
  c.suspend.enabled = true;
  if (const auto s = root.optional("suspend")) {
    s->allow_only({"clear_s", "probe_s", "max_retries", "max_suspended_h", "min_free_mb"});
    if (s->has("clear_s")) c.suspend.clear_s = (*s)["clear_s"].as_double(0.0, 86400.0);
    if (s->has("probe_s")) c.suspend.probe_s = (*s)["probe_s"].as_double(0.1, 3600.0);
    if (s->has("max_retries")) {
      c.suspend.max_retries = static_cast<std::size_t>((*s)["max_retries"].as_int(0, 100));
    }
    if (s->has("max_suspended_h")) {
      c.suspend.max_suspended_s = 3600.0 * (*s)["max_suspended_h"].as_double(0.01, 168.0);
    }
    if (s->has("min_free_mb")) {
      c.suspend.min_free_bytes = static_cast<std::uint64_t>((*s)["min_free_mb"].as_int(0, 1 << 20))
                                 << 20;
    }
  }
  if (root.has("notify")) c.notify = root["notify"].as_string();
  if (root.has("max_request_bytes")) {
    c.max_request_bytes =
        static_cast<std::size_t>(root["max_request_bytes"].as_int(1024, 16 << 20));
  }
  if (root.has("max_connections")) {
    c.max_connections = static_cast<std::size_t>(root["max_connections"].as_int(1, FD_SETSIZE));
  }
  if (c.max_connections + reserved_descriptors > descriptor_limit) {
    (root.has("max_connections") ? root["max_connections"] : root)
        .fail(std::to_string(c.max_connections) + " connections and the " +
              std::to_string(reserved_descriptors) +
              " descriptors the bench keeps for itself exceed the open-file limit " +
              std::to_string(descriptor_limit) +
              " (RLIMIT_NOFILE, LimitNOFILE= in the unit; at most FD_SETSIZE " +
              std::to_string(FD_SETSIZE) + ")");
  }
  c.reserved_connections = std::min<std::size_t>(16, c.max_connections / 4);
  if (root.has("reserved_connections")) {
    c.reserved_connections = static_cast<std::size_t>(
        root["reserved_connections"].as_int(0, static_cast<std::int64_t>(c.max_connections) - 1));
  }
  c.max_connections_per_peer = std::min<std::size_t>(200, c.max_connections);
  if (root.has("max_connections_per_peer")) {
    c.max_connections_per_peer = static_cast<std::size_t>(
        root["max_connections_per_peer"].as_int(1, static_cast<std::int64_t>(c.max_connections)));
  }
  if (root.has("idle_timeout_s")) c.idle_timeout_s = root["idle_timeout_s"].as_double(1.0, 86400.0);
  if (root.has("line_timeout_s")) c.line_timeout_s = root["line_timeout_s"].as_double(0.5, 3600.0);
  return c;
}

}  // namespace bench::daemon
