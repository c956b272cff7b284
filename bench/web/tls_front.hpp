#pragma once

#include <atomic>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/ssl/context.hpp>

namespace bench::web {

/// The console's HTTPS listener: TLS (OpenSSL through Asio) on the public address, each
/// connection's plain bytes passed to the HTTP server on a loopback port of its own.
///
/// Debian 12's civetweb loads OpenSSL at run time by the 1.1 names, one of which OpenSSL 3 no
/// longer exports, and crashes at the first TLS request; so the console keeps TLS here.
/// Bounds: at most `max_connections` at once (one more is closed at once); the handshake must
/// end within `handshake_timeout_s`; a connection on which nothing moves either way for
/// `idle_timeout_s` is closed (an open page's stream sends something every 15 s).
class TlsFront {
 public:
  struct Limits {
    std::size_t max_connections = 128;
    double handshake_timeout_s = 10.0;
    double idle_timeout_s = 60.0;
  };

  /// Listens on host:port (0: a free port) with the certificate and key of `pem`, passing
  /// connections to 127.0.0.1:`backend_port`. \throws std::runtime_error naming the file or the
  /// address when the certificate cannot be used or the port cannot be listened on.
  TlsFront(const std::string& host, unsigned short port, const std::filesystem::path& pem,
           unsigned short backend_port, Limits limits);
  /// Closes the listener and every connection.
  ~TlsFront();
  TlsFront(const TlsFront&) = delete;
  TlsFront& operator=(const TlsFront&) = delete;

  /// The port it listens on.
  unsigned short port() const;

 private:
  void accept();

  asio::io_context io_;
  asio::ssl::context tls_;
  asio::ip::tcp::acceptor acceptor_;
  asio::ip::tcp::endpoint backend_;
  Limits limits_;
  std::shared_ptr<std::atomic<std::size_t>> open_ = std::make_shared<std::atomic<std::size_t>>(0);
  std::thread thread_;
};

}  // namespace bench::web
