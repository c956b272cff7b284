#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/ssl/context.hpp>

namespace bench::web {

/// The console's public listener where civetweb cannot be it: HTTPS, or an IPv6 address. Each
/// connection's plain bytes go to the HTTP server on a loopback port of its own.
///
/// Debian 12's civetweb loads OpenSSL at run time by the 1.1 names, one of which OpenSSL 3 no
/// longer exports, and crashes at the first TLS request; and it is built without IPv6. So the
/// console keeps TLS and IPv6 here, on Asio.
/// Bounds: at most `max_connections` at once, and at most `max_per_client` from one client
/// address (one more is closed at once), so that no client holds them all; the TLS handshake must
/// end within `handshake_timeout_s`; a connection on which nothing moves either way for
/// `idle_timeout_s` is closed (an open page's stream sends something every 15 s).
class Front {
 public:
  struct Limits {
    std::size_t max_connections = 128;
    std::size_t max_per_client = 32;
    double handshake_timeout_s = 10.0;
    double idle_timeout_s = 60.0;
  };

  /// Listens on host:port (0: a free port), with TLS when `pem` (the certificate and its key) is
  /// given, passing connections to 127.0.0.1:`backend_port`. \throws std::runtime_error naming
  /// the file or the address when the certificate cannot be used or the port cannot be listened
  /// on.
  Front(const std::string& host, unsigned short port, const std::filesystem::path& pem,
        unsigned short backend_port, Limits limits);
  /// Closes the listener and every connection.
  ~Front();
  Front(const Front&) = delete;
  Front& operator=(const Front&) = delete;

  /// The port it listens on.
  unsigned short port() const;

  struct Counts;  ///< the open connections, in all and by client (front.cpp)

 private:
  void accept();

  asio::io_context io_;
  std::optional<asio::ssl::context> tls_;  ///< none: plain TCP
  asio::ip::tcp::acceptor acceptor_;
  asio::ip::tcp::endpoint backend_;
  Limits limits_;
  std::shared_ptr<Counts> counts_;  ///< shared with the connections, which may outlive the loop
  std::thread thread_;
};

}  // namespace bench::web
