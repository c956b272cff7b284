#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/local/stream_protocol.hpp>
#include <asio/steady_timer.hpp>

#include "bench/daemon/control_api.hpp"
#include "bench/daemon/daemon_config.hpp"

namespace bench::daemon {

/// The control API's listeners on the daemon's event loop: the Unix socket (mode 0660) and, when
/// configured, TCP. One JSON request per line, one reply line each, any number per connection.
/// Every connection is bounded: at most max_connections open at once, of which TCP takes at most
/// max_connections - reserved_connections (the rest are the Unix socket's), and one peer (a
/// user on the socket, by SO_PEERCRED; an address over TCP) at most max_connections_per_peer;
/// one more gets a one-line refusal and is closed. A connection is closed after idle_timeout_s
/// without a request (or with a reply it does not read), refused and closed when a started line
/// does not end within line_timeout_s or grows longer than max_request_bytes.
class ApiServer {
 public:
  /// Binds the listeners. A socket file left by a crash is replaced; one that a running daemon
  /// answers on is not. \throws std::system_error / std::runtime_error naming the address.
  ApiServer(asio::io_context& io, const DaemonConfig& config, ControlApi& api);
  /// Closes the listeners and removes the socket file.
  ~ApiServer();
  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  /// "HOST:PORT" of the TCP listener (its real port), or empty without one.
  std::string tcp_address() const;

  /// What every connection is held to, and how many are open; shared with the connections,
  /// which may outlive the server while the event loop winds down.
  struct Limits {
    std::size_t max_bytes = 0;
    std::chrono::steady_clock::duration idle{};
    std::chrono::steady_clock::duration line{};
    std::size_t open = 0;
    std::map<std::string, std::size_t>
        peers;  ///< connections open per peer ("uid 1000", an address)
  };

 private:
  /// Accepts the next connection on `acceptor`; after an accept error (EMFILE: no descriptor
  /// left) it waits on `backoff` before it tries again, instead of spinning on the error.
  template <class Acceptor>
  void accept(Acceptor& acceptor, asio::steady_timer& backoff, bool over_tcp);
  /// Serves a new connection, or refuses it over a limit.
  template <class Socket>
  void admit(Socket socket, bool over_tcp);
  /// Why a new connection of `peer` is refused, or empty when it is admitted.
  std::string refusal(const std::string& peer, bool over_tcp) const;

  const DaemonConfig& config_;
  ControlApi& api_;
  std::shared_ptr<Limits> limits_;
  asio::local::stream_protocol::acceptor unix_;
  asio::steady_timer unix_backoff_;
  std::optional<asio::ip::tcp::acceptor> tcp_;
  asio::steady_timer tcp_backoff_;
  bool accept_failing_ = false;  ///< logged once when accepting starts to fail, once when it heals
  /// Refusals over a limit since the last one logged (logged once a minute at most).
  std::size_t refused_ = 0;
  std::chrono::steady_clock::time_point refusal_logged_{};
};

}  // namespace bench::daemon
