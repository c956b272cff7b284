#include "bench/daemon/daemon_config.hpp"

#include <arpa/inet.h>

#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"

namespace bench::daemon {
namespace {

namespace fs = std::filesystem;
using devices::config::YamlNode;

fs::path path_of(const YamlNode& n, const fs::path& dir) {
  const std::string text = n.as_string();
  if (text.empty()) n.fail("an empty path");
  return (dir / text).lexically_normal();
}

}  // namespace

bool is_loopback(const std::string& address) {
  if (address == "localhost" || address == "::1") return true;
  in_addr v4{};
  return ::inet_pton(AF_INET, address.c_str(), &v4) == 1 && (ntohl(v4.s_addr) >> 24) == 127;
}

DaemonConfig load_daemon_config(const fs::path& file) {
  const YamlNode root = devices::config::load_yaml_file(file);
  root.allow_only({"bench", "data_dir", "socket", "tcp", "log", "time_scale", "suspend", "notify",
                   "max_request_bytes"});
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
    if (tcp->has("token")) t.token = (*tcp)["token"].as_string();
    if (!t.token.empty() && t.token.size() < 16) {
      (*tcp)["token"].fail("a token of fewer than 16 characters is too easy to guess");
    }
    if (t.token.empty() && !is_loopback(t.address)) {
      tcp->fail("a TCP listener on " + t.address +
                " (not loopback) needs a token: anyone on the network could steer the bench");
    }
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
  return c;
}

}  // namespace bench::daemon
