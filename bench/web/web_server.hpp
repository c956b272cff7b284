#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench/web/bench_monitor.hpp"
#include "bench/web/front.hpp"
#include "bench/web/web_config.hpp"

struct mg_connection;
struct mg_context;

namespace bench::web {

/// A file the console serves from memory: its type and its bytes.
struct Asset {
  std::string type;
  std::string body;
};

/// The console's HTTP server (civetweb): the page and its scripts from memory, the API
/// (docs/web-console.md), each bench's event stream, and the daemons' reports.
///
/// civetweb serves each connection on a worker thread of a fixed pool, and bounds what a
/// client can hold: the request head must arrive within request_timeout_s in all (a client that
/// never finishes it is cut off), every read and write must progress within it, and keep-alive
/// is off, so an idle connection holds no thread. An event stream holds its thread while its
/// page is open: at most max_streams of them, with threads to spare for every other request.
class WebServer {
 public:
  /// Starts listening. \param assets  the files by URL path ("/", "/assets/console.js", ...).
  /// \throws std::runtime_error naming the address when it cannot listen (civetweb's reason).
  WebServer(const WebConfig& config, std::map<std::string, Asset> assets);
  /// Closes the event streams and stops the server.
  ~WebServer();
  WebServer(const WebServer&) = delete;
  WebServer& operator=(const WebServer&) = delete;

  /// The port it listens on (the one chosen for port 0).
  int port() const noexcept { return port_; }
  /// "http://HOST:PORT/" or "https://...".
  std::string url() const;

  /// What a request may do.
  enum class Role { none, viewer, operator_ };

  /// civetweb's entry for every request (public for its C callback).
  int serve(mg_connection* conn);

 private:
  /// Stops the front, the streams, the HTTP server and the monitors, in that order.
  void shut_down();
  Role role_of(mg_connection* conn) const;
  /// Refuses a request that a browser sent from a page of another origin (its Origin or
  /// Sec-Fetch-Site says so). \throws HttpError 403.
  void check_origin(mg_connection* conn) const;
  int serve_api(mg_connection* conn, const std::string& method, const std::string& path, Role role);
  int serve_events(mg_connection* conn, BenchMonitor& monitor);
  int serve_report(mg_connection* conn, const std::string& path);
  BenchMonitor& bench_of(const std::string& query) const;

  WebConfig config_;
  std::map<std::string, Asset> assets_;
  std::vector<std::unique_ptr<BenchMonitor>> monitors_;
  std::atomic<std::size_t> streams_{0};
  std::atomic<bool> stopping_{false};
  mg_context* context_ = nullptr;
  std::unique_ptr<Front> front_;  ///< the public listener for HTTPS or IPv6; none: civetweb's own
  int port_ = 0;
};

}  // namespace bench::web
