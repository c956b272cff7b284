#include "devices/can/socketcand_server.hpp"

#include <algorithm>
#include <array>
#include <deque>
#include <list>
#include <mutex>
#include <utility>

#include <asio/ip/tcp.hpp>
#include <asio/post.hpp>
#include <asio/steady_timer.hpp>
#include <asio/write.hpp>
#include <time.h>

namespace devices::can {

namespace {

using asio::ip::tcp;

// The daemon stamps frames with the kernel's receive time, which is CLOCK_REALTIME; a frame
// without a time of its own gets the same clock here.
std::int64_t realtime_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// The daemon's replies, byte for byte (socketcand.c, state_nobus.c, state_raw.c).
constexpr std::string_view hi_reply = "< hi >";
constexpr std::string_view ok_reply = "< ok >";
constexpr std::string_view echo_reply = "< echo >";
constexpr std::string_view unknown_reply = "< error unknown command >";
constexpr std::string_view no_bus_reply = "< error could not open bus >";

}  // namespace

struct SocketcandServer::Core : std::enable_shared_from_this<Core> {
  Core(asio::io_context& io_context, SocketcandServerOptions opts, FrameHandler frame_handler)
      : io(io_context),
        acceptor(io_context),
        options(std::move(opts)),
        handler(std::move(frame_handler)) {}

  void accept();
  void deliver(std::error_code ec, const Frame& frame) {
    if (!closed_for_handler && handler) handler(ec, frame);
  }

  asio::io_context& io;
  tcp::acceptor acceptor;
  SocketcandServerOptions options;
  FrameHandler handler;
  bool closed_for_handler = false;  // io-thread view of close(): no handler calls after it
  std::uint16_t bound_port = 0;
  std::string endpoint_text;

  mutable std::mutex mutex;  // guards everything below and the Session fields marked so
  std::list<std::shared_ptr<Session>> sessions;
  SocketcandServerCounters counters;
  bool closed = false;
};

// One client connection: the daemon's state machine (no bus -> BCM -> raw) and the output
// queue. Handlers run on the io_context; broadcast() touches only the fields under core->mutex.
struct SocketcandServer::Session : std::enable_shared_from_this<Session> {
  enum class Mode { no_bus, bcm, raw_settling, raw, closing };

  Session(std::shared_ptr<Core> owner, tcp::socket connected)
      : core(std::move(owner)), socket(std::move(connected)), settle(core->io) {
    std::error_code ec;
    const auto remote = socket.remote_endpoint(ec);
    if (!ec) peer = remote.address().to_string() + ":" + std::to_string(remote.port());
  }

  void start() {
    reply(hi_reply);
    read();
  }

  void read() {
    socket.async_read_some(
        asio::buffer(read_buffer),
        [self = shared_from_this()](std::error_code ec, std::size_t n) { self->on_read(ec, n); });
  }

  void on_read(std::error_code ec, std::size_t n) {
    // Any read error (end of file, reset, close()) ends the session; there is nobody to report
    // it to but the counters, which keep the session's drops after it leaves the list.
    if (ec) {
      end();
      return;
    }
    splitter.append({read_buffer.data(), n});
    std::string message;
    bool garbage = false;
    for (;;) {
      const bool got = splitter.next(message, garbage);
      if (garbage) command_error(TransportErrc::malformed_message);
      if (!got) break;
      handle(message);
    }
    if (mode_now() != Mode::closing) read();
  }

  Mode mode_now() {
    std::lock_guard lock(core->mutex);
    return mode;
  }

  void handle(const std::string& message) {
    Mode m = mode_now();
    if (m == Mode::raw_settling) {
      begin_streaming();  // a command proves the client has read the rawmode ok
      m = Mode::raw;
    }
    if (m == Mode::closing) return;
    if (m == Mode::no_bus) {
      handle_no_bus(message);
      return;
    }
    if (message == "< rawmode >" && m == Mode::bcm) {
      set_mode(Mode::raw_settling);
      reply(ok_reply);
      settle.expires_after(core->options.stream_delay);
      settle.async_wait([self = shared_from_this()](std::error_code ec) {
        if (!ec) self->begin_streaming();
      });
    } else if (message == "< bcmmode >" && m == Mode::raw) {
      set_mode(Mode::bcm);  // drops (and counts) the frames still queued
      reply(ok_reply);
    } else if (message == echo_reply) {
      reply(echo_reply);
    } else if (message.starts_with("< send ")) {
      Frame frame;
      if (const auto ec = socketcand::parse_send(message, frame)) {
        command_error(ec);  // the daemon answers nothing either
        return;
      }
      frame.timestamp_ns = realtime_ns();
      {
        std::lock_guard lock(core->mutex);
        ++core->counters.frames_received;
      }
      core->deliver({}, frame);
    } else if (message.starts_with("< fdsend ")) {
      command_error(TransportErrc::unsupported_message);  // CAN FD: a frame lost, so reported
      reply(unknown_reply);
    } else {
      // The BCM commands (add, update, delete, filter, subscribe...) and the other modes are
      // outside the subset: the daemon's answer to a command it does not know.
      count_command_error();
      reply(unknown_reply);
    }
  }

  void handle_no_bus(const std::string& message) {
    if (message.starts_with("< open ") && message.size() > 9 &&
        message.compare(message.size() - 2, 2, " >") == 0) {
      const std::string bus = message.substr(7, message.size() - 9);
      const auto& channels = core->options.channels;
      if (std::find(channels.begin(), channels.end(), bus) != channels.end()) {
        set_mode(Mode::bcm);
        reply(ok_reply);
        return;
      }
      // As the daemon: the error, then the connection ends.
      {
        std::lock_guard lock(core->mutex);
        close_after_write = true;
      }
      reply(no_bus_reply);
      return;
    }
    count_command_error();
    reply(unknown_reply);
  }

  // Leaving raw mode discards what was queued for it: counted as dropped, never sent later in
  // a mode where the client does not expect frames.
  void set_mode(Mode m) {
    std::lock_guard lock(core->mutex);
    if (m == Mode::bcm || m == Mode::closing) {
      dropped += pending_frames;
      core->counters.frames_dropped += pending_frames;
      pending.clear();
      pending_frames = 0;
    }
    mode = m;
  }

  void begin_streaming() {
    settle.cancel();
    std::lock_guard lock(core->mutex);
    if (mode != Mode::raw_settling) return;
    mode = Mode::raw;
    kick_locked();
  }

  void command_error(std::error_code ec) {
    count_command_error();
    core->deliver(ec, Frame{});
  }

  void count_command_error() {
    std::lock_guard lock(core->mutex);
    ++core->counters.command_errors;
  }

  // Control replies go out one per write, never merged with frames, so each reaches a
  // client that reads after every command as a read of its own.
  void reply(std::string_view text) {
    std::lock_guard lock(core->mutex);
    control.emplace_back(text);
    kick_locked();
  }

  // Under core->mutex, from broadcast() on any thread.
  void queue_frame_locked(const std::string& text) {
    if (mode != Mode::raw && mode != Mode::raw_settling) return;
    if (pending_frames >= core->options.max_queued_frames) {
      ++dropped;
      ++core->counters.frames_dropped;
      return;
    }
    pending += text;
    ++pending_frames;
    kick_locked();
  }

  // Starts the write loop when it is idle and has something to write. Posted, because
  // broadcast() runs on other threads and the socket belongs to the io_context's thread.
  void kick_locked() {
    if (writing) return;
    const bool frames_ready = mode == Mode::raw && pending_frames > 0;
    if (control.empty() && !frames_ready && !close_after_write) return;
    writing = true;
    asio::post(socket.get_executor(), [self = shared_from_this()] { self->write(); });
  }

  void write() {
    {
      std::lock_guard lock(core->mutex);
      frames_in_write = 0;
      if (!control.empty()) {
        write_buffer = std::move(control.front());
        control.pop_front();
      } else if (mode == Mode::raw && pending_frames > 0) {
        write_buffer.clear();
        std::swap(write_buffer, pending);  // every queued frame in one write
        frames_in_write = pending_frames;
        pending_frames = 0;
      } else {
        writing = false;
        if (close_after_write) {
          mode = Mode::closing;
          std::error_code ignored;
          socket.shutdown(tcp::socket::shutdown_both, ignored);
        }
        return;
      }
    }
    asio::async_write(socket, asio::buffer(write_buffer),
                      [self = shared_from_this()](std::error_code ec, std::size_t) {
                        if (ec) {
                          self->end();
                          return;
                        }
                        {
                          std::lock_guard lock(self->core->mutex);
                          self->sent += self->frames_in_write;
                        }
                        self->write();
                      });
  }

  // The connection is over (error, end of file or close()): leave the server's list. Called
  // from the read and the write completion alike; the second call finds nothing left to do.
  void end() {
    settle.cancel();
    std::error_code ignored;
    socket.close(ignored);
    std::lock_guard lock(core->mutex);
    if (mode != Mode::closing) {
      dropped += pending_frames;
      core->counters.frames_dropped += pending_frames;
      pending.clear();
      pending_frames = 0;
      mode = Mode::closing;
    }
    core->sessions.remove(shared_from_this());
  }

  SocketcandClientInfo info_locked() const {
    return {peer, mode == Mode::raw, sent, dropped, pending_frames};
  }

  std::shared_ptr<Core> core;
  tcp::socket socket;
  asio::steady_timer settle;
  std::array<char, 4096> read_buffer{};
  socketcand::MessageSplitter splitter;
  std::string peer;
  std::string write_buffer;  // the write in flight (io thread)
  std::size_t frames_in_write = 0;

  // Under core->mutex:
  Mode mode = Mode::no_bus;
  std::deque<std::string> control;
  std::string pending;  // queued frames' text, back to back
  std::size_t pending_frames = 0;
  bool writing = false;
  bool close_after_write = false;
  std::uint64_t sent = 0;
  std::uint64_t dropped = 0;
};

// One accept at a time, re-armed after each connection; an accept error other than close()
// (e.g. EMFILE) is skipped so one refused client does not stop the server.
void SocketcandServer::Core::accept() {
  acceptor.async_accept([self = shared_from_this()](std::error_code ec, tcp::socket socket) {
    if (ec) {
      if (ec != asio::error::operation_aborted && self->acceptor.is_open()) self->accept();
      return;
    }
    std::error_code ignored;
    socket.set_option(tcp::no_delay(true), ignored);  // as the daemon: one message, one segment
    if (self->options.socket_send_buffer > 0) {
      socket.set_option(asio::socket_base::send_buffer_size(self->options.socket_send_buffer),
                        ignored);
    }
    auto session = std::make_shared<Session>(self, std::move(socket));
    {
      std::lock_guard lock(self->mutex);
      if (self->closed) return;
      self->sessions.push_back(session);
      ++self->counters.clients_accepted;
    }
    session->start();
    self->accept();
  });
}

SocketcandServer::SocketcandServer(std::shared_ptr<Core> core) : core_(std::move(core)) {}

std::unique_ptr<SocketcandServer> SocketcandServer::open(asio::io_context& io,
                                                         const SocketcandServerOptions& options,
                                                         FrameHandler handler,
                                                         std::error_code& ec) {
  ec.clear();
  auto core = std::make_shared<Core>(io, options, std::move(handler));
  const auto address = asio::ip::make_address(options.address, ec);
  if (ec) return nullptr;
  const tcp::endpoint endpoint(address, options.port);
  auto& acceptor = core->acceptor;
  acceptor.open(endpoint.protocol(), ec);
  if (!ec) acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor.bind(endpoint, ec);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return nullptr;
  const auto bound = acceptor.local_endpoint(ec);
  if (ec) return nullptr;
  core->bound_port = bound.port();
  core->endpoint_text = bound.address().to_string() + ":" + std::to_string(bound.port());
  core->accept();
  return std::unique_ptr<SocketcandServer>(new SocketcandServer(std::move(core)));
}

std::unique_ptr<SocketcandServer> SocketcandServer::open(asio::io_context& io,
                                                         const SocketcandServerOptions& options,
                                                         FrameHandler handler) {
  std::error_code ec;
  auto server = open(io, options, std::move(handler), ec);
  if (ec) {
    throw std::system_error(
        ec, "socketcand server on " + options.address + ":" + std::to_string(options.port));
  }
  return server;
}

SocketcandServer::~SocketcandServer() {
  close();
}

std::uint16_t SocketcandServer::port() const noexcept {
  return core_->bound_port;
}

std::string SocketcandServer::endpoint() const {
  return core_->endpoint_text;
}

// Formats once, then appends the same text to every client's queue under the one lock: the
// cost per client is a string append, whatever the number of clients.
std::error_code SocketcandServer::broadcast(const Frame& frame) {
  std::string text;
  const std::int64_t t = frame.timestamp_ns > 0 ? frame.timestamp_ns : realtime_ns();
  if (const auto ec = socketcand::format_frame(frame, t, text)) return ec;
  std::lock_guard lock(core_->mutex);
  if (core_->closed) return std::make_error_code(std::errc::not_connected);
  ++core_->counters.frames_broadcast;
  for (const auto& session : core_->sessions)
    session->queue_frame_locked(text);
  return {};
}

std::vector<SocketcandClientInfo> SocketcandServer::clients() const {
  std::lock_guard lock(core_->mutex);
  std::vector<SocketcandClientInfo> out;
  out.reserve(core_->sessions.size());
  for (const auto& session : core_->sessions)
    out.push_back(session->info_locked());
  return out;
}

std::size_t SocketcandServer::streaming_clients() const {
  std::lock_guard lock(core_->mutex);
  return static_cast<std::size_t>(
      std::count_if(core_->sessions.begin(), core_->sessions.end(),
                    [](const auto& s) { return s->mode == Session::Mode::raw; }));
}

std::size_t SocketcandServer::deepest_queue() const {
  std::lock_guard lock(core_->mutex);
  std::size_t deepest = 0;
  for (const auto& session : core_->sessions)
    deepest = std::max(deepest, session->pending_frames);
  return deepest;
}

SocketcandServerCounters SocketcandServer::counters() const {
  std::lock_guard lock(core_->mutex);
  return core_->counters;
}

// Sessions leave the list here, so their own end() finds nothing to remove; their pending
// completions run later (operation_aborted) and only release their memory.
void SocketcandServer::close() {
  std::list<std::shared_ptr<Session>> sessions;
  {
    std::lock_guard lock(core_->mutex);
    if (core_->closed) return;
    core_->closed = true;
    sessions.swap(core_->sessions);
  }
  core_->closed_for_handler = true;
  std::error_code ignored;
  core_->acceptor.close(ignored);
  for (const auto& session : sessions) {
    session->settle.cancel();
    session->socket.close(ignored);
  }
}

}  // namespace devices::can
