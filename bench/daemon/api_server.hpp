#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/local/stream_protocol.hpp>

#include "bench/daemon/control_api.hpp"
#include "bench/daemon/daemon_config.hpp"

namespace bench::daemon {

/// The control API's listeners on the daemon's event loop: the Unix socket (mode 0660) and, when
/// configured, TCP. One JSON request per line, one reply line each, any number per connection;
/// a line longer than the config's max_request_bytes gets an error reply and the connection is
/// closed.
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

 private:
  void accept_unix();
  void accept_tcp();

  const DaemonConfig& config_;
  ControlApi& api_;
  asio::local::stream_protocol::acceptor unix_;
  std::optional<asio::ip::tcp::acceptor> tcp_;
};

}  // namespace bench::daemon
