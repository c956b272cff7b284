#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/daemon/api_client.hpp"
#include "devices/config/yaml_node.hpp"

/// `bench web`: the technician's web console, a client of one or more benchd control APIs
/// (docs/web-console.md).
namespace bench::web {

/// One bench the console shows: its daemon and the folder its campaigns are submitted from.
struct BenchLink {
  std::string name;  ///< shown on the page; unique
  daemon::DaemonAddress daemon;
  std::filesystem::path campaigns;  ///< the campaign files the queue page offers
};

/// A `bench web` config (docs/web-console.md), from its file and the command line.
struct WebConfig {
  std::string listen_host = "127.0.0.1";
  std::uint16_t listen_port = 8080;  ///< 0: a free port (printed at start)
  std::vector<BenchLink> benches;
  std::string viewer_token;    ///< read-only pages; empty: not configured, see token_file
  std::string operator_token;  ///< control as well
  /// Where the tokens are kept when the config gives none: made there on the first start
  /// (token_file.hpp). Empty: the default (default_token_file()).
  std::filesystem::path token_file;
  std::filesystem::path certificate;  ///< PEM: certificate and private key; empty: plain HTTP
  bool insecure_http = false;         ///< plain HTTP off loopback, shown in a banner on every page
  /// Event streams (open pages) at once; one more is refused with 503. Each holds a thread.
  std::size_t max_streams = 64;
  /// A request's head must arrive, and every later read or write progress, within this [s].
  double request_timeout_s = 10.0;
  /// A longer request body is refused (requests are a few keys of JSON).
  std::size_t max_body_bytes = 64 << 10;
  double poll_s = 0.5;     ///< how often each daemon's status is read
  double history_h = 6.0;  ///< the temperature plot's span
};

/// Loads a config file: `listen`, `benches` (name, daemon, token, campaigns), `viewer_token`,
/// `operator_token`, `tls.certificate`, `insecure_http`, the limits. Relative paths are
/// relative to the file. \throws devices::InputError naming file:line:key.
WebConfig load_web_config(const std::filesystem::path& file);

/// Reads the viewer's and the operator's tokens (keys viewer_token, operator_token) of a config or
/// of the tokens' file: both or neither, different, each 16 characters at least of what a cookie
/// can carry (printable ASCII without '"', ',', ';' or '\\'). \throws devices::InputError naming
/// file:line:key.
void read_tokens(const devices::config::YamlNode& root, WebConfig& config);

/// Sets where the console listens from "HOST:PORT" (an IP address or localhost; "[::1]:8080").
/// \throws std::invalid_argument saying what is not an address or a port.
void set_listen(WebConfig& config, const std::string& text);

/// Why `name` cannot name a bench, or empty: 1 to 40 characters (code points) of UTF-8 text
/// without a control character.
std::string bench_name_fault(const std::string& name);

/// The console's tokens' file when neither the config nor --token-file names one:
/// `web-tokens.yaml` beside the config, or without one `$XDG_CONFIG_HOME/bench/web-tokens.yaml`
/// (`~/.config/bench/...`).
std::filesystem::path default_token_file(const std::filesystem::path& config);

/// A daemon's address from its command-line or config form: HOST:PORT (no slash, a port number
/// after the last colon) is its TCP listener, with `token`; anything else a Unix socket's path.
daemon::DaemonAddress daemon_address(const std::string& text, const std::string& token);

/// Whether a listen host is a loopback address ("127.x.y.z", "::1", "localhost").
bool is_loopback(const std::string& host);

/// Refuses a config the console must not start with: no bench, two benches of one name, no
/// tokens, or off loopback in plain HTTP without insecure_http.
/// \throws std::invalid_argument saying what is missing and how to give it.
void check_web_config(const WebConfig& config);

}  // namespace bench::web
