#include "bench/web/tls_front.hpp"

#include <array>
#include <chrono>
#include <stdexcept>

#include <asio/connect.hpp>
#include <asio/ip/address.hpp>
#include <asio/ssl/stream.hpp>
#include <asio/steady_timer.hpp>
#include <asio/write.hpp>

namespace bench::web {
namespace {

using asio::ip::tcp;

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

// One connection: the TLS side, the plain side, and a timer that ends it when nothing moves.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket client, asio::ssl::context& tls, const tcp::endpoint& backend,
          const TlsFront::Limits& limits, std::shared_ptr<std::atomic<std::size_t>> open)
      : client_(std::move(client), tls),
        backend_(client_.get_executor()),
        timer_(client_.get_executor()),
        endpoint_(backend),
        limits_(limits),
        open_(std::move(open)) {}
  ~Session() { open_->fetch_sub(1); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void start() {
    arm(limits_.handshake_timeout_s);
    client_.async_handshake(asio::ssl::stream_base::server,
                            [self = shared_from_this()](const asio::error_code& ec) {
                              if (ec) return self->close();
                              self->connect();
                            });
  }

 private:
  void connect() {
    backend_.async_connect(endpoint_, [self = shared_from_this()](const asio::error_code& ec) {
      if (ec) return self->close();
      self->arm(self->limits_.idle_timeout_s);
      self->pump(self->client_, self->backend_, self->up_);
      self->pump(self->backend_, self->client_, self->down_);
    });
  }

  // The timer is moved on by every transfer; when it fires, the connection has been still.
  void arm(double s) {
    timer_.expires_after(seconds(s));
    timer_.async_wait([self = shared_from_this()](const asio::error_code& ec) {
      if (!ec) self->close();
    });
  }

  // Passes what `from` reads to `to`, one read at a time, until either side ends.
  template <class From, class To>
  void pump(From& from, To& to, std::array<char, 16384>& buffer) {
    from.async_read_some(asio::buffer(buffer), [self = shared_from_this(), &from, &to, &buffer](
                                                   const asio::error_code& ec, std::size_t n) {
      if (ec) return self->close();
      self->arm(self->limits_.idle_timeout_s);
      asio::async_write(to, asio::buffer(buffer, n),
                        [self, &from, &to, &buffer](const asio::error_code& written, std::size_t) {
                          if (written) return self->close();
                          self->pump(from, to, buffer);
                        });
    });
  }

  // Both sides closed at once: the pending operations end with errors and drop their hold.
  void close() {
    asio::error_code ignored;
    timer_.cancel();
    client_.lowest_layer().close(ignored);
    backend_.close(ignored);
  }

  asio::ssl::stream<tcp::socket> client_;
  tcp::socket backend_;
  asio::steady_timer timer_;
  tcp::endpoint endpoint_;
  TlsFront::Limits limits_;
  std::shared_ptr<std::atomic<std::size_t>> open_;
  std::array<char, 16384> up_{};
  std::array<char, 16384> down_{};
};

}  // namespace

TlsFront::TlsFront(const std::string& host, unsigned short port, const std::filesystem::path& pem,
                   unsigned short backend_port, Limits limits)
    : tls_(asio::ssl::context::tls_server),
      acceptor_(io_),
      backend_(asio::ip::make_address("127.0.0.1"), backend_port),
      limits_(limits) {
  tls_.set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                   asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                   asio::ssl::context::no_tlsv1_1 | asio::ssl::context::single_dh_use);
  asio::error_code ec;
  tls_.use_certificate_chain_file(pem.string(), ec);
  if (!ec) tls_.use_private_key_file(pem.string(), asio::ssl::context::pem, ec);
  if (ec) {
    throw std::runtime_error(pem.string() + ": not a PEM file with a certificate and its key (" +
                             ec.message() + ")");
  }
  const tcp::endpoint endpoint(asio::ip::make_address(host == "localhost" ? "127.0.0.1" : host, ec),
                               port);
  if (!ec) acceptor_.open(endpoint.protocol(), ec);
  if (!ec) acceptor_.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor_.bind(endpoint, ec);
  if (!ec) acceptor_.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("bench web cannot listen on " + host + ":" + std::to_string(port) +
                             ": " + ec.message());
  }
  accept();
  thread_ = std::thread([this] { io_.run(); });
}

TlsFront::~TlsFront() {
  io_.stop();
  thread_.join();
}

unsigned short TlsFront::port() const {
  return acceptor_.local_endpoint().port();
}

void TlsFront::accept() {
  acceptor_.async_accept([this](const asio::error_code& ec, tcp::socket socket) {
    if (!ec) {
      if (open_->fetch_add(1) >= limits_.max_connections) {
        open_->fetch_sub(1);  // over the cap: closed at once, holding nothing
      } else {
        std::make_shared<Session>(std::move(socket), tls_, backend_, limits_, open_)->start();
      }
    } else if (ec == asio::error::operation_aborted) {
      return;
    }
    // EMFILE and the like: try again shortly rather than spin.
    if (ec && ec != asio::error::connection_aborted) {
      auto timer = std::make_shared<asio::steady_timer>(io_, std::chrono::milliseconds(200));
      timer->async_wait([this, timer](const asio::error_code&) { accept(); });
      return;
    }
    accept();
  });
}

}  // namespace bench::web
