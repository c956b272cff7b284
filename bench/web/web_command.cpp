// `bench web`: the technician's web console (docs/web-console.md).
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <pthread.h>
#include <unistd.h>

#include "bench/commands.hpp"
#include "bench/web/token_file.hpp"
#include "bench/web/web_assets.hpp"
#include "bench/web/web_config.hpp"
#include "bench/web/web_server.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace bench {
namespace {

struct WebOptions {
  std::string config;
  std::vector<std::string> daemons;
  std::string token;
  std::string campaigns = "/etc/bench/campaigns";
  std::string listen;
  std::string certificate;
  std::string token_file;
  bool insecure_http = false;
};

web::WebConfig config_of(const WebOptions& o) {
  web::WebConfig c = o.config.empty() ? web::WebConfig{} : web::load_web_config(o.config);
  if (!o.listen.empty()) {
    try {
      web::set_listen(c, o.listen);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--listen: ") + e.what());
    }
  }
  std::vector<std::string> daemons = o.daemons;
  if (daemons.empty() && c.benches.empty()) {
    const char* socket = std::getenv("BENCH_SOCKET");
    daemons.emplace_back(socket != nullptr && *socket != '\0' ? socket : "/run/bench/benchd.sock");
  }
  for (std::size_t i = 0; i < daemons.size(); ++i) {
    // NAME=ADDRESS, or the address alone (named "bench", or "bench N" among several).
    std::string address = daemons[i];
    std::string name = daemons.size() + c.benches.size() == 1
                           ? "bench"
                           : "bench " + std::to_string(c.benches.size() + 1);
    const auto eq = address.find('=');
    if (eq != std::string::npos && address.find('/') > eq) {
      name = address.substr(0, eq);
      address = address.substr(eq + 1);
      if (const std::string fault = web::bench_name_fault(name); !fault.empty()) {
        throw std::invalid_argument("--daemon '" + devices::printable(daemons[i]) + "': " + fault);
      }
    }
    if (address.empty())
      throw std::invalid_argument("--daemon '" + daemons[i] + "' has no address");
    web::BenchLink link{name, web::daemon_address(address, o.token), o.campaigns};
    if (!link.daemon.tcp.empty() && o.token.empty()) {
      throw std::invalid_argument("--daemon " + address +
                                  " is TCP: give its token with --token or $BENCH_TOKEN");
    }
    c.benches.push_back(std::move(link));
  }
  if (!o.certificate.empty()) c.certificate = o.certificate;
  if (o.insecure_http) c.insecure_http = true;
  if (!o.token_file.empty()) {
    if (!c.viewer_token.empty()) {
      throw std::invalid_argument("--token-file: the config gives the tokens already");
    }
    c.token_file = o.token_file;
  }
  if (c.viewer_token.empty() && c.token_file.empty()) {
    c.token_file = web::default_token_file(o.config);
  }
  return c;
}

void run_web(const WebOptions& o) {
  web::WebConfig config;
  std::optional<web::TokenFile> tokens;
  try {
    config = config_of(o);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());  // a usage error: exit 2, as for a bad option
  }
  if (config.viewer_token.empty()) {
    try {
      tokens = web::load_token_file(config, web::socket_group(config.benches));
    } catch (const devices::InputError&) {
      throw;  // its bad tokens, named file:line:key
    } catch (const std::runtime_error& e) {
      throw CLI::ValidationError(std::string("the tokens' file ") + e.what());
    }
  }
  try {
    web::check_web_config(config);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError(e.what());
  }
  std::map<std::string, web::Asset> assets = web::console_assets();
  try {
    assets["/assets/chart.js"] = {"text/javascript; charset=utf-8",
                                  devices::read_text_file(web::chart_js)};
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string(e.what()) +
                             " (the plots need Chart.js: apt-get install libjs-chart.js)");
  }
  // SIGINT and SIGTERM are waited for here; every thread started after this inherits the mask.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  // A page that closes mid-write must not end the program.
  std::signal(SIGPIPE, SIG_IGN);
  const web::WebServer server(config, std::move(assets));
  std::cout << "web " << server.url() << std::endl;
  if (tokens) {
    std::cout << "tokens: " << (tokens->created ? "new ones in " : "")
              << devices::printable(tokens->file.string()) << std::endl;
    // Shown once, to whoever started the console at a terminal; never to a log or a journal,
    // which others may read.
    if (tokens->created && ::isatty(STDOUT_FILENO) == 1) {
      std::cout << "operator sign-in: " << server.url() << "#token=" << config.operator_token
                << std::endl;
    }
  }
  for (const web::BenchLink& b : config.benches) {
    std::cout << "bench '" << devices::printable(b.name) << "': benchd at "
              << devices::printable(daemon::describe(b.daemon)) << ", campaigns from "
              << devices::printable(b.campaigns.string()) << std::endl;
  }
  int signal = 0;
  sigwait(&stop_signals, &signal);
}

}  // namespace

void add_web_command(CLI::App& app) {
  auto o = std::make_shared<WebOptions>();
  if (const char* token = std::getenv("BENCH_TOKEN")) o->token = token;
  CLI::App* cmd = app.add_subcommand(
      "web",
      "The technician's web console: the bench live, the queue and the reports in a browser, "
      "served over HTTP as a client of benchd's control API");
  cmd->add_option("--config", o->config,
                  "Its config (docs/web-console.md): benches, tokens, TLS, limits")
      ->check(CLI::ExistingFile);
  cmd->add_option("--daemon", o->daemons,
                  "A benchd to show: [NAME=]SOCKET or [NAME=]HOST:PORT; repeat for several "
                  "(default: $BENCH_SOCKET or /run/bench/benchd.sock)");
  cmd->add_option("--token", o->token,
                  "The token of the --daemon TCP listeners (default: $BENCH_TOKEN)");
  cmd->add_option("--campaigns", o->campaigns,
                  "The folder of campaign files the queue page offers for the --daemon benches")
      ->capture_default_str();
  cmd->add_option("--listen", o->listen,
                  "HOST:PORT to serve on (default 127.0.0.1:8080; off loopback it needs tokens "
                  "and TLS or --insecure-http)");
  cmd->add_option("--certificate", o->certificate,
                  "A PEM file with the TLS certificate and its private key: serve HTTPS")
      ->check(CLI::ExistingFile);
  cmd->add_option("--token-file", o->token_file,
                  "Where the viewer's and operator's tokens are kept when the config gives none, "
                  "made on the first start (default: web-tokens.yaml beside --config, else "
                  "~/.config/bench/web-tokens.yaml)");
  cmd->add_flag("--insecure-http", o->insecure_http,
                "Serve plain HTTP off loopback (tokens in clear text; every page says so)");
  cmd->callback([o] { run_web(*o); });
}

}  // namespace bench
