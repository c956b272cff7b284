#include "bench/web/front.hpp"

#include <array>
#include <chrono>
#include <map>
#include <stdexcept>
#include <type_traits>

#include <asio/connect.hpp>
#include <asio/ip/address.hpp>
#include <asio/ssl/stream.hpp>
#include <asio/steady_timer.hpp>
#include <asio/write.hpp>

namespace bench::web {

// Used on the loop's thread only (and by the connections' destructors once it has ended).
struct Front::Counts {
  std::size_t open = 0;
  std::map<asio::ip::address, std::size_t> by_client;

  // Whether one more connection from `from` is within the limits; counted when it is.
  bool admit(const asio::ip::address& from, const Limits& limits) {
    std::size_t& mine = by_client[from];
    if (open >= limits.max_connections || mine >= limits.max_per_client) {
      if (mine == 0) by_client.erase(from);
      return false;
    }
    ++open;
    ++mine;
    return true;
  }
  void release(const asio::ip::address& from) {
    --open;
    if (--by_client[from] == 0) by_client.erase(from);
  }
};

namespace {

using asio::ip::tcp;

std::chrono::steady_clock::duration seconds(double s) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(s));
}

// One connection: the client's side (TLS or plain), the HTTP server's side, and a timer that
// ends it when nothing moves.
template <class Stream>
class Session : public std::enable_shared_from_this<Session<Stream>> {
 public:
  Session(Stream client, const tcp::endpoint& backend, const Front::Limits& limits,
          std::shared_ptr<Front::Counts> counts, asio::ip::address from)
      : client_(std::move(client)),
        backend_(client_.get_executor()),
        timer_(client_.get_executor()),
        endpoint_(backend),
        limits_(limits),
        counts_(std::move(counts)),
        from_(std::move(from)) {}
  ~Session() { counts_->release(from_); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  void start() {
    if constexpr (std::is_same_v<Stream, tcp::socket>) {
      connect();
    } else {
      arm(limits_.handshake_timeout_s);
      client_.async_handshake(asio::ssl::stream_base::server,
                              [self = this->shared_from_this()](const asio::error_code& ec) {
                                if (ec) return self->close();
                                self->connect();
                              });
    }
  }

 private:
  void connect() {
    backend_.async_connect(endpoint_,
                           [self = this->shared_from_this()](const asio::error_code& ec) {
                             if (ec) return self->close();
                             self->arm(self->limits_.idle_timeout_s);
                             self->pump(self->client_, self->backend_, self->up_);
                             self->pump(self->backend_, self->client_, self->down_);
                           });
  }

  // The timer is moved on by every transfer; when it fires, the connection has been still.
  void arm(double s) {
    timer_.expires_after(seconds(s));
    timer_.async_wait([self = this->shared_from_this()](const asio::error_code& ec) {
      if (!ec) self->close();
    });
  }

  // Passes what `from` reads to `to`, one read at a time, until either side ends.
  template <class From, class To>
  void pump(From& from, To& to, std::array<char, 16384>& buffer) {
    from.async_read_some(asio::buffer(buffer), [self = this->shared_from_this(), &from, &to,
                                                &buffer](const asio::error_code& ec,
                                                         std::size_t n) {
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

  Stream client_;
  tcp::socket backend_;
  asio::steady_timer timer_;
  tcp::endpoint endpoint_;
  Front::Limits limits_;
  std::shared_ptr<Front::Counts> counts_;
  asio::ip::address from_;
  std::array<char, 16384> up_{};
  std::array<char, 16384> down_{};
};

}  // namespace

Front::Front(const std::string& host, unsigned short port, const std::filesystem::path& pem,
             unsigned short backend_port, Limits limits)
    : acceptor_(io_),
      backend_(asio::ip::make_address("127.0.0.1"), backend_port),
      limits_(limits),
      counts_(std::make_shared<Counts>()) {
  asio::error_code ec;
  if (!pem.empty()) {
    tls_.emplace(asio::ssl::context::tls_server);
    tls_->set_options(asio::ssl::context::default_workarounds | asio::ssl::context::no_sslv2 |
                      asio::ssl::context::no_sslv3 | asio::ssl::context::no_tlsv1 |
                      asio::ssl::context::no_tlsv1_1 | asio::ssl::context::single_dh_use);
    tls_->use_certificate_chain_file(pem.string(), ec);
    if (!ec) tls_->use_private_key_file(pem.string(), asio::ssl::context::pem, ec);
    if (ec) {
      throw std::runtime_error(pem.string() + ": not a PEM file with a certificate and its key (" +
                               ec.message() + ")");
    }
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

Front::~Front() {
  io_.stop();
  thread_.join();
}

unsigned short Front::port() const {
  return acceptor_.local_endpoint().port();
}

void Front::accept() {
  acceptor_.async_accept([this](const asio::error_code& ec, tcp::socket socket) {
    if (!ec) {
      asio::error_code peer;
      const asio::ip::address from = socket.remote_endpoint(peer).address();
      // Over a limit (in all, or this client's): closed at once, holding nothing.
      if (!peer && counts_->admit(from, limits_)) {
        if (tls_) {
          std::make_shared<Session<asio::ssl::stream<tcp::socket>>>(
              asio::ssl::stream<tcp::socket>(std::move(socket), *tls_), backend_, limits_, counts_,
              from)
              ->start();
        } else {
          std::make_shared<Session<tcp::socket>>(std::move(socket), backend_, limits_, counts_,
                                                 from)
              ->start();
        }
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
