#include "bench/web/web_config.hpp"

#include <set>
#include <stdexcept>

#include <arpa/inet.h>

#include "bench/daemon/daemon_config.hpp"
#include "devices/config/yaml_node.hpp"

namespace bench::web {
namespace {

namespace fs = std::filesystem;
using devices::config::YamlNode;

fs::path path_of(const YamlNode& n, const fs::path& dir) {
  const std::string text = n.as_string();
  if (text.empty()) n.fail("an empty path");
  return (dir / text).lexically_normal();
}

}  // namespace

void set_listen(WebConfig& config, const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument("'" + text + "' is not HOST:PORT");
  }
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  in_addr v4{};
  in6_addr v6{};
  if (host != "localhost" && ::inet_pton(AF_INET, host.c_str(), &v4) != 1 &&
      ::inet_pton(AF_INET6, host.c_str(), &v6) != 1) {
    throw std::invalid_argument("'" + host + "' is not an IP address");
  }
  const std::string port = text.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) > 65535) {
    throw std::invalid_argument("'" + port + "' is not a port (0 to 65535)");
  }
  config.listen_host = host;
  config.listen_port = static_cast<std::uint16_t>(std::stoi(port));
}

daemon::DaemonAddress daemon_address(const std::string& text, const std::string& token) {
  daemon::DaemonAddress a;
  // A path has a slash; HOST:PORT has none and ends in a port number.
  const auto colon = text.rfind(':');
  const bool tcp = text.find('/') == std::string::npos && colon != std::string::npos &&
                   colon + 1 < text.size() &&
                   text.find_first_not_of("0123456789", colon + 1) == std::string::npos;
  if (tcp) {
    a.tcp = text;
    a.token = token;
  } else {
    a.socket = text;
  }
  return a;
}

bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr v4{};
  return ::inet_pton(AF_INET, host.c_str(), &v4) == 1 && (ntohl(v4.s_addr) >> 24) == 127;
}

WebConfig load_web_config(const fs::path& file) {
  const YamlNode root = devices::config::load_yaml_file(file);
  root.allow_only({"listen", "benches", "viewer_token", "operator_token", "tls", "insecure_http",
                   "max_streams", "request_timeout_s", "max_body_bytes", "poll_s", "history_h"});
  const fs::path dir = fs::absolute(file).parent_path();
  WebConfig c;
  if (root.has("listen")) {
    try {
      set_listen(c, root["listen"].as_string());
    } catch (const std::invalid_argument& e) {
      root["listen"].fail(e.what());
    }
  }
  if (const auto benches = root.optional("benches")) {
    for (const YamlNode& b : benches->items()) {
      b.allow_only({"name", "daemon", "token", "campaigns"});
      BenchLink link;
      link.name = b["name"].as_string();
      if (link.name.empty() || link.name.size() > 40)
        b["name"].fail("a name of 1 to 40 characters");
      const std::string token = b.has("token") ? daemon::token_of(b["token"]) : "";
      const std::string address = b["daemon"].as_string();
      if (address.empty()) b["daemon"].fail("an empty address");
      link.daemon = daemon_address(address, token);
      if (!link.daemon.tcp.empty() && token.empty()) {
        b["daemon"].fail("a daemon over TCP needs its token (key token)");
      }
      if (!link.daemon.socket.empty()) link.daemon.socket = path_of(b["daemon"], dir).string();
      link.campaigns = path_of(b["campaigns"], dir);
      c.benches.push_back(std::move(link));
    }
  }
  if (root.has("viewer_token")) c.viewer_token = daemon::token_of(root["viewer_token"]);
  if (root.has("operator_token")) c.operator_token = daemon::token_of(root["operator_token"]);
  if (root.has("viewer_token") != root.has("operator_token")) {
    root.fail("give both viewer_token and operator_token, or neither");
  }
  if (!c.viewer_token.empty() && c.viewer_token == c.operator_token) {
    root["operator_token"].fail("the operator token must differ from the viewer token");
  }
  if (const auto tls = root.optional("tls")) {
    tls->allow_only({"certificate"});
    c.certificate = path_of((*tls)["certificate"], dir);
    if (!fs::is_regular_file(c.certificate)) {
      (*tls)["certificate"].fail("no certificate file " + c.certificate.string());
    }
  }
  if (root.has("insecure_http")) c.insecure_http = root["insecure_http"].as_bool();
  if (root.has("max_streams")) {
    c.max_streams = static_cast<std::size_t>(root["max_streams"].as_int(1, 512));
  }
  if (root.has("request_timeout_s")) {
    c.request_timeout_s = root["request_timeout_s"].as_double(0.5, 300.0);
  }
  if (root.has("max_body_bytes")) {
    c.max_body_bytes = static_cast<std::size_t>(root["max_body_bytes"].as_int(1024, 1 << 20));
  }
  if (root.has("poll_s")) c.poll_s = root["poll_s"].as_double(0.1, 60.0);
  if (root.has("history_h")) c.history_h = root["history_h"].as_double(0.1, 72.0);
  return c;
}

void check_web_config(const WebConfig& c) {
  if (c.benches.empty()) throw std::invalid_argument("no bench to show: give --daemon or benches");
  std::set<std::string> names;
  for (const BenchLink& b : c.benches) {
    if (!names.insert(b.name).second) {
      throw std::invalid_argument("two benches are named '" + b.name + "'");
    }
  }
  if (is_loopback(c.listen_host)) return;
  if (c.viewer_token.empty()) {
    throw std::invalid_argument(
        "bench web listens on " + c.listen_host +
        ", off loopback, so it needs viewer_token and operator_token in its --config "
        "(anyone on the network could otherwise steer the bench)");
  }
  if (c.certificate.empty() && !c.insecure_http) {
    throw std::invalid_argument(
        "bench web listens on " + c.listen_host +
        ", off loopback: give tls.certificate in its --config, or --insecure-http to send the "
        "tokens in clear text");
  }
}

}  // namespace bench::web
