#include "bench/web/web_config.hpp"

#include <algorithm>
#include <cstdlib>
#include <set>
#include <stdexcept>

#include <arpa/inet.h>

#include "bench/daemon/daemon_config.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/text.hpp"

namespace bench::web {
namespace {

namespace fs = std::filesystem;
using devices::config::YamlNode;

fs::path path_of(const YamlNode& n, const fs::path& dir) {
  const std::string text = n.as_string();
  if (text.empty()) n.fail("an empty path");
  return (dir / text).lexically_normal();
}

// A cookie's value carries these bytes only (RFC 6265, cookie-octet): printable ASCII without
// '"', ',', ';', '\\' and the blank. A token is its session cookie's value.
bool cookie_octet(char ch) {
  const auto b = static_cast<unsigned char>(ch);
  return b >= 0x21 && b <= 0x7E && b != '"' && b != ',' && b != ';' && b != '\\';
}

// A viewer's or an operator's token: a token (daemon::token_of: 16 characters at least, no blank
// or control character) that a cookie can carry whole.
std::string console_token(const YamlNode& node) {
  std::string token = daemon::token_of(node);
  const auto bad = std::find_if_not(token.cbegin(), token.cend(), cookie_octet);
  if (bad != token.end()) {
    node.fail(
        "a console token is kept in a cookie, so it is printable ASCII without '\"', ',', "
        "';' or '\\' (this one has " +
        devices::printable(std::string(1, *bad)) + " at byte offset " +
        std::to_string(bad - token.cbegin()) + ")");
  }
  return token;
}

}  // namespace

void set_listen(WebConfig& config, const std::string& text) {
  const daemon::HostPort a = daemon::parse_host_port(text);
  in_addr v4{};
  in6_addr v6{};
  if (a.host != "localhost" && ::inet_pton(AF_INET, a.host.c_str(), &v4) != 1 &&
      ::inet_pton(AF_INET6, a.host.c_str(), &v6) != 1) {
    throw std::invalid_argument("'" + a.host + "' is not an IP address");
  }
  config.listen_host = a.host;
  config.listen_port = a.port;
}

std::string bench_name_fault(const std::string& name) {
  if (!devices::find_text_fault(name) && devices::character_count(name) > 40) {
    return "the name is " + std::to_string(devices::character_count(name)) +
           " characters long, longer than 40";
  }
  if (const auto fault = devices::title_fault(name)) return "the name " + *fault;
  return {};
}

fs::path default_token_file(const fs::path& config) {
  if (!config.empty()) return fs::absolute(config).parent_path() / "web-tokens.yaml";
  const char* xdg = std::getenv("XDG_CONFIG_HOME");
  const char* home = std::getenv("HOME");
  const fs::path base = xdg != nullptr && *xdg == '/'     ? fs::path(xdg)
                        : home != nullptr && *home == '/' ? fs::path(home) / ".config"
                                                          : fs::path();
  if (base.empty()) {
    throw std::invalid_argument(
        "no folder for the console's tokens ($HOME is not set): give --token-file");
  }
  return base / "bench" / "web-tokens.yaml";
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

void read_tokens(const YamlNode& root, WebConfig& c) {
  if (root.has("viewer_token")) c.viewer_token = console_token(root["viewer_token"]);
  if (root.has("operator_token")) c.operator_token = console_token(root["operator_token"]);
  if (root.has("viewer_token") != root.has("operator_token")) {
    root.fail("give both viewer_token and operator_token, or neither");
  }
  if (!c.viewer_token.empty() && c.viewer_token == c.operator_token) {
    root["operator_token"].fail("the operator token must differ from the viewer token");
  }
}

WebConfig load_web_config(const fs::path& file) {
  const YamlNode root = devices::config::load_yaml_file(file);
  root.allow_only({"listen", "benches", "viewer_token", "operator_token", "token_file", "tls",
                   "insecure_http", "max_streams", "request_timeout_s", "max_body_bytes", "poll_s",
                   "history_h"});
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
    if (benches->items().empty())
      benches->fail("no bench: give one at least, or leave benches out");
    for (const YamlNode& b : benches->items()) {
      b.allow_only({"name", "daemon", "token", "campaigns"});
      BenchLink link;
      link.name = b["name"].as_string();
      if (const std::string fault = bench_name_fault(link.name); !fault.empty()) {
        b["name"].fail(fault + " (a name is 1 to 40 characters)");
      }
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
  read_tokens(root, c);
  if (root.has("token_file")) {
    if (!c.viewer_token.empty()) {
      root["token_file"].fail("the config gives the tokens already: give them or token_file");
    }
    c.token_file = path_of(root["token_file"], dir);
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
    if (const std::string fault = bench_name_fault(b.name); !fault.empty()) {
      throw std::invalid_argument("bench '" + devices::printable(b.name) + "': " + fault);
    }
    if (!names.insert(b.name).second) {
      throw std::invalid_argument("two benches are named '" + b.name + "'");
    }
  }
  // Every request is decided by its token, loopback included: any local account can reach a
  // loopback port, and none may steer the bench through the console unless benchd's socket lets
  // it (the tokens' file is readable by that socket's group only, token_file.hpp).
  if (c.viewer_token.empty() || c.operator_token.empty()) {
    throw std::invalid_argument("bench web needs its viewer's and operator's tokens");
  }
  if (is_loopback(c.listen_host)) return;
  if (c.certificate.empty() && !c.insecure_http) {
    throw std::invalid_argument(
        "bench web listens on " + c.listen_host +
        ", off loopback: give tls.certificate in its --config, or --insecure-http to send the "
        "tokens in clear text");
  }
}

}  // namespace bench::web
