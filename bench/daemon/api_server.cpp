#include "bench/daemon/api_server.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <stdexcept>
#include <utility>

#include <asio/write.hpp>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include "bench/daemon/api_client.hpp"

namespace bench::daemon {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// After an accept error, the listener waits this long before it tries again: long enough that
// a daemon out of descriptors does not spin a core, short enough that a freed one is soon used.
constexpr auto accept_backoff = std::chrono::milliseconds(200);

// One connection: request lines in, reply lines out, until the client closes it or a limit
// does. At most one request is in hand at a time (the next line is read after the reply), so a
// connection holds at most max_request_bytes and one chunk of input.
template <class Socket>
class Session : public std::enable_shared_from_this<Session<Socket>> {
 public:
  Session(Socket socket, ControlApi& api, std::shared_ptr<ApiServer::Limits> limits, bool over_tcp,
          std::string peer)
      : socket_(std::move(socket)),
        timer_(socket_.get_executor()),
        api_(api),
        limits_(std::move(limits)),
        over_tcp_(over_tcp),
        peer_(std::move(peer)) {
    ++limits_->open;
    ++limits_->peers[peer_];
  }
  ~Session() {
    --limits_->open;
    const auto held = limits_->peers.find(peer_);
    if (--held->second == 0) limits_->peers.erase(held);
  }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // The next request: one already received (pipelined), or more input.
  void read() {
    const auto end = std::find(buffer_.begin(), buffer_.end(), '\n');
    if (end != buffer_.end()) {
      std::string line(buffer_.begin(), end);
      buffer_.erase(buffer_.begin(), end + 1);
      line_started_ = Clock::now();  // for what follows the line, if anything
      if (!line.empty() && line.back() == '\r') line.pop_back();
      timer_.cancel();  // no deadline while the daemon works on the request
      reading_ = false;
      api_.handle(line, over_tcp_, [self = this->shared_from_this()](std::string reply) {
        self->reply(std::move(reply), true);
      });
      return;
    }
    if (buffer_.size() > limits_->max_bytes) {
      // Refused, and the rest is not read.
      reply(api_.too_long(buffer_.size(), over_tcp_), false);
      return;
    }
    // Between requests the idle timeout runs; a line once started must end in its own time.
    reading_ = true;
    arm(buffer_.empty() ? Clock::now() + limits_->idle : line_started_ + limits_->line);
    socket_.async_read_some(asio::buffer(chunk_), [self = this->shared_from_this()](
                                                      const asio::error_code& ec, std::size_t n) {
      if (ec) return;  // closed by the client, or by a timeout
      if (self->buffer_.empty()) self->line_started_ = Clock::now();
      self->buffer_.append(self->chunk_.data(), n);
      self->read();
    });
  }

 private:
  void reply(std::string text, bool more) {
    reply_ = std::move(text) + "\n";
    reading_ = false;
    arm(Clock::now() + limits_->idle);  // a client that does not read its reply is idle too
    asio::async_write(
        socket_, asio::buffer(reply_),
        [self = this->shared_from_this(), more](const asio::error_code& ec, std::size_t /*n*/) {
          if (!ec && more) {
            self->read();
          } else {
            self->timer_.cancel();  // nothing holds the session: it ends and closes
          }
        });
  }

  // The deadline of the pending read or write. The timer holds the session weakly: the
  // connection ends when its I/O does.
  void arm(Clock::time_point deadline) {
    timer_.expires_at(deadline);
    timer_.async_wait([weak = this->weak_from_this()](const asio::error_code& ec) {
      const auto self = weak.lock();
      // A deadline moved since this wait began belongs to a newer wait.
      if (!self || ec || self->timer_.expiry() > Clock::now()) return;
      self->expired();
    });
  }

  void expired() {
    asio::error_code ec;
    if (reading_ && !buffer_.empty()) {
      // Half a line: the client is told, then closed.
      socket_.cancel(ec);
      reply(ControlApi::error_reply(
                fmt::format("the request line did not end within {:g} s (line_timeout_s)",
                            std::chrono::duration<double>(limits_->line).count())),
            false);
      return;
    }
    // Idle, or a reply the client does not read: closed; the pending operation ends with it.
    socket_.close(ec);
  }

  Socket socket_;
  asio::steady_timer timer_;
  ControlApi& api_;
  std::shared_ptr<ApiServer::Limits> limits_;
  bool over_tcp_;
  std::string peer_;  // its key in Limits::peers
  bool reading_ = false;
  std::string buffer_;  // input not yet handled
  Clock::time_point line_started_{};
  std::array<char, 4096> chunk_{};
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

// Who is at the other end: its user on the Unix socket (the kernel's peer credentials, which a
// client cannot forge), its address over TCP.
std::string peer_of(asio::local::stream_protocol::socket& socket) {
  ucred credentials{};
  socklen_t size = sizeof credentials;
  if (::getsockopt(socket.native_handle(), SOL_SOCKET, SO_PEERCRED, &credentials, &size) != 0) {
    return "uid unknown";
  }
  return "uid " + std::to_string(credentials.uid);
}

std::string peer_of(asio::ip::tcp::socket& socket) {
  asio::error_code ec;
  const asio::ip::tcp::endpoint remote = socket.remote_endpoint(ec);
  if (ec) return "address unknown";
  asio::ip::address address = remote.address();
  // An IPv4 client of a dual-stack listener is the same peer as over IPv4.
  if (address.is_v6() && address.to_v6().is_v4_mapped()) {
    address = asio::ip::make_address_v4(asio::ip::v4_mapped, address.to_v6());
  }
  return address.to_string();
}

// A duration of the config's seconds.
Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

}  // namespace

ApiServer::ApiServer(asio::io_context& io, const DaemonConfig& config, ControlApi& api)
    : config_(config),
      api_(api),
      limits_(std::make_shared<Limits>(Limits{config.max_request_bytes,
                                              seconds(config.idle_timeout_s),
                                              seconds(config.line_timeout_s),
                                              0,
                                              {}})),
      unix_(bind_unix(io, config.socket)),
      unix_backoff_(io),
      tcp_backoff_(io) {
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
    accept(*tcp_, tcp_backoff_, true);
  }
  accept(unix_, unix_backoff_, false);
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
  return host_port_text(e.address().to_string(), e.port());
}

template <class Acceptor>
void ApiServer::accept(Acceptor& acceptor, asio::steady_timer& backoff, bool over_tcp) {
  acceptor.async_accept([this, &acceptor, &backoff, over_tcp](
                            const asio::error_code& ec,
                            typename Acceptor::protocol_type::socket s) {
    if (ec == asio::error::operation_aborted) return;
    if (ec) {
      // EMFILE, ENFILE, ENOBUFS...: the connection waits in the backlog, and accepting again at
      // once would fail again at once.
      if (!accept_failing_) {
        spdlog::warn("the control API cannot accept a connection ({}); trying again every {} ms",
                     ec.message(), accept_backoff.count());
      }
      accept_failing_ = true;
      backoff.expires_after(accept_backoff);
      backoff.async_wait([this, &acceptor, &backoff, over_tcp](const asio::error_code& wait) {
        if (!wait) accept(acceptor, backoff, over_tcp);
      });
      return;
    }
    if (accept_failing_) spdlog::info("the control API accepts connections again");
    accept_failing_ = false;
    admit(std::move(s), over_tcp);
    accept(acceptor, backoff, over_tcp);
  });
}

std::string ApiServer::refusal(const std::string& peer, bool over_tcp) const {
  const std::size_t tcp_cap = config_.max_connections - config_.reserved_connections;
  if (limits_->open >= config_.max_connections || (over_tcp && limits_->open >= tcp_cap)) {
    std::string why = "refused: benchd serves at most " + std::to_string(config_.max_connections) +
                      " connections at once (max_connections)";
    if (over_tcp && config_.reserved_connections > 0) {
      why += ", the last " + std::to_string(config_.reserved_connections) +
             " of them over its Unix socket only (reserved_connections)";
    }
    return why + "; try again later";
  }
  const auto held = limits_->peers.find(peer);
  if (held != limits_->peers.end() && held->second >= config_.max_connections_per_peer) {
    return "refused: benchd serves at most " + std::to_string(config_.max_connections_per_peer) +
           " connections at once to one peer (max_connections_per_peer), and " + peer +
           " holds them; try again later";
  }
  return {};
}

template <class Socket>
void ApiServer::admit(Socket socket, bool over_tcp) {
  std::string peer = peer_of(socket);
  const std::string why = refusal(peer, over_tcp);
  if (why.empty()) {
    std::make_shared<Session<Socket>>(std::move(socket), api_, limits_, over_tcp, std::move(peer))
        ->read();
    return;
  }
  // Over a limit: told why in one line, and closed. The write cannot block: it goes into the
  // new connection's empty send buffer (non-blocking, so it could not hold the loop anyway).
  asio::error_code ec;
  socket.non_blocking(true, ec);
  const std::string line = ControlApi::error_reply(why) + "\n";
  socket.write_some(asio::buffer(line), ec);
  socket.shutdown(asio::socket_base::shutdown_both, ec);
  socket.close(ec);
  ++refused_;
  const auto now = Clock::now();
  if (now - refusal_logged_ >= std::chrono::minutes(1)) {
    spdlog::warn(
        "the control API refused {} connection(s) over its limits (max_connections {}, {} of them "
        "kept for the Unix socket, {} a peer)",
        refused_, config_.max_connections, config_.reserved_connections,
        config_.max_connections_per_peer);
    refused_ = 0;
    refusal_logged_ = now;
  }
}

}  // namespace bench::daemon
