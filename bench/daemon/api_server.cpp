#include "bench/daemon/api_server.hpp"

#include <memory>
#include <stdexcept>
#include <utility>

#include <asio/read_until.hpp>
#include <asio/streambuf.hpp>
#include <asio/write.hpp>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

namespace bench::daemon {
namespace {

namespace fs = std::filesystem;

// One connection: request lines in, reply lines out, until the client closes it.
template <class Socket>
class Session : public std::enable_shared_from_this<Session<Socket>> {
 public:
  Session(Socket socket, ControlApi& api, std::size_t max_bytes, bool over_tcp)
      : socket_(std::move(socket)), api_(api), buffer_(max_bytes + 1), over_tcp_(over_tcp) {}

  void read() {
    asio::async_read_until(
        socket_, buffer_, '\n',
        [self = this->shared_from_this()](const asio::error_code& ec, std::size_t n) {
          if (ec == asio::error::not_found) {
            // The buffer filled without a line's end: refused, and the rest is not read.
            self->reply(self->api_.too_long(), false);
            return;
          }
          if (ec) return;  // closed by the client
          const auto data = self->buffer_.data();
          std::string line(asio::buffers_begin(data),
                           asio::buffers_begin(data) + static_cast<std::ptrdiff_t>(n - 1));
          self->buffer_.consume(n);
          if (!line.empty() && line.back() == '\r') line.pop_back();
          self->reply(self->api_.handle(line, self->over_tcp_), true);
        });
  }

 private:
  void reply(std::string text, bool more) {
    reply_ = std::move(text) + "\n";
    asio::async_write(
        socket_, asio::buffer(reply_),
        [self = this->shared_from_this(), more](const asio::error_code& ec, std::size_t /*n*/) {
          if (!ec && more) self->read();
        });
  }

  Socket socket_;
  ControlApi& api_;
  asio::streambuf buffer_;
  bool over_tcp_;
  std::string reply_;
};

asio::local::stream_protocol::acceptor bind_unix(asio::io_context& io, const fs::path& path) {
  using asio::local::stream_protocol;
  fs::create_directories(path.parent_path());
  if (fs::exists(path)) {
    stream_protocol::socket probe(io);
    asio::error_code ec;
    probe.connect(stream_protocol::endpoint(path.string()), ec);
    if (!ec) throw std::runtime_error(path.string() + ": another benchd answers on this socket");
    fs::remove(path);
  }
  // Created owner- and group-writable only (0660): the lab's group may steer the bench.
  const mode_t mask = ::umask(0117);
  stream_protocol::acceptor acceptor(io);
  asio::error_code ec;
  acceptor.open(stream_protocol(), ec);
  if (!ec) acceptor.bind(stream_protocol::endpoint(path.string()), ec);
  ::umask(mask);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) throw std::system_error(ec, path.string());
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                            fs::perms::group_write);
  return acceptor;
}

}  // namespace

ApiServer::ApiServer(asio::io_context& io, const DaemonConfig& config, ControlApi& api)
    : config_(config), api_(api), unix_(bind_unix(io, config.socket)) {
  if (config.tcp) {
    const asio::ip::tcp::endpoint endpoint(
        asio::ip::make_address(config.tcp->address == "localhost" ? "127.0.0.1"
                                                                  : config.tcp->address),
        config.tcp->port);
    tcp_.emplace(io);
    asio::error_code ec;
    tcp_->open(endpoint.protocol(), ec);
    if (!ec) tcp_->set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) tcp_->bind(endpoint, ec);
    if (!ec) tcp_->listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      throw std::system_error(
          ec, "tcp " + config.tcp->address + ":" + std::to_string(config.tcp->port));
    }
    accept_tcp();
  }
  accept_unix();
}

ApiServer::~ApiServer() {
  asio::error_code ec;
  unix_.close(ec);
  if (tcp_) tcp_->close(ec);
  fs::remove(config_.socket, ec);
}

std::string ApiServer::tcp_address() const {
  if (!tcp_) return {};
  const asio::ip::tcp::endpoint e = tcp_->local_endpoint();
  return e.address().to_string() + ":" + std::to_string(e.port());
}

void ApiServer::accept_unix() {
  unix_.async_accept([this](const asio::error_code& ec, asio::local::stream_protocol::socket s) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) {
      std::make_shared<Session<asio::local::stream_protocol::socket>>(
          std::move(s), api_, config_.max_request_bytes, false)
          ->read();
    }
    accept_unix();
  });
}

void ApiServer::accept_tcp() {
  tcp_->async_accept([this](const asio::error_code& ec, asio::ip::tcp::socket s) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec) {
      std::make_shared<Session<asio::ip::tcp::socket>>(std::move(s), api_,
                                                       config_.max_request_bytes, true)
          ->read();
    }
    accept_tcp();
  });
}

}  // namespace bench::daemon
