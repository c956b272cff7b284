#include "devices/can/socketcand_client.hpp"

#include <array>
#include <functional>
#include <mutex>
#include <utility>

#include <asio/connect.hpp>
#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/post.hpp>
#include <asio/write.hpp>
#include <unistd.h>

namespace devices::can {

namespace {

using asio::ip::tcp;

// The handshake as a chain of asynchronous steps on a private io_context, so connect() can
// bound it with run_for() whether or not the caller's io_context runs.
struct Handshake {
  Handshake(tcp::socket& s, socketcand::MessageSplitter& m) : socket(s), splitter(m) {}

  tcp::socket& socket;
  socketcand::MessageSplitter& splitter;
  std::array<char, 512> buffer{};
  std::string out;
  std::string last_reply;  // the server's message that broke the handshake, for what()
  std::error_code result;
  bool done = false;

  void finish(std::error_code ec) {
    result = ec;
    done = true;
  }

  void expect(std::string_view want, const std::function<void()>& next) {
    std::string message;
    bool garbage = false;
    if (splitter.next(message, garbage)) {
      if (garbage || message != want) {
        last_reply = message;
        finish(TransportErrc::handshake_failed);
        return;
      }
      next();
      return;
    }
    if (garbage) {
      finish(TransportErrc::handshake_failed);
      return;
    }
    socket.async_read_some(asio::buffer(buffer),
                           [this, want, next](std::error_code ec, std::size_t n) {
                             if (ec) {
                               finish(ec);
                               return;
                             }
                             splitter.append({buffer.data(), n});
                             expect(want, next);
                           });
  }

  void say(std::string text, const std::function<void()>& next) {
    out = std::move(text);
    asio::async_write(socket, asio::buffer(out), [this, next](std::error_code ec, std::size_t) {
      if (ec) {
        finish(ec);
      } else {
        next();
      }
    });
  }

  void run(const tcp::resolver::results_type& endpoints, const std::string& channel) {
    asio::async_connect(socket, endpoints,
                        [this, channel](std::error_code ec, const tcp::endpoint&) {
                          if (ec) {
                            finish(ec);
                            return;
                          }
                          std::error_code ignored;
                          socket.set_option(tcp::no_delay(true), ignored);
                          expect("< hi >", [this, channel] {
                            say("< open " + channel + " >", [this] {
                              expect("< ok >", [this] {
                                say("< rawmode >", [this] {
                                  expect("< ok >", [this] {
                                    // Proves to a SocketcandServer that the ok was read, so frames
                                    // may flow now; a real daemon just echoes it.
                                    say("< echo >", [this] { finish({}); });
                                  });
                                });
                              });
                            });
                          });
                        });
  }
};

}  // namespace

struct SocketcandClient::State : std::enable_shared_from_this<State> {
  State(asio::io_context& io, std::size_t max_queued) : socket(io), max_queued_frames(max_queued) {}

  // Connects and shakes hands; on success `state` holds the connection on `io`.
  static std::error_code connect(asio::io_context& io, const SocketcandClientOptions& options,
                                 std::shared_ptr<State>& state, std::string& last_reply);

  void read() {
    socket.async_read_some(
        asio::buffer(buffer),
        [self = shared_from_this()](std::error_code ec, std::size_t n) { self->on_read(ec, n); });
  }

  // Reading only after the handler has seen everything already read is the client's flow
  // control: a slow handler leaves the data in the kernel and TCP holds the server back.
  void on_read(std::error_code ec, std::size_t n) {
    if (destroyed) return;
    if (ec) {
      stop(ec);
      return;
    }
    splitter.append({buffer.data(), n});
    if (process_buffered()) read();
  }

  // Hands every complete message to the handler; false when the handler closed the client.
  bool process_buffered() {
    std::string message;
    bool garbage = false;
    for (;;) {
      const bool got = splitter.next(message, garbage);
      if (garbage) handler(TransportErrc::malformed_message, Frame{});
      if (closed || destroyed) return false;
      if (!got) return true;
      dispatch(message);
      if (closed || destroyed) return false;
    }
  }

  void dispatch(const std::string& message) {
    if (message.starts_with("< frame ")) {
      Frame frame;
      const auto ec = socketcand::parse_frame(message, frame);
      handler(ec, ec ? Frame{} : frame);
    } else if (message == "< echo >") {
      // The reply to the client's own echo (or a keep-alive): carries nothing.
    } else if (message.starts_with("< error")) {
      handler(TransportErrc::server_error, Frame{});
    } else if (message.starts_with("< fdframe ") || message.starts_with("< rtr ") ||
               message.starts_with("< stat ") || message.starts_with("< pdu ")) {
      handler(TransportErrc::unsupported_message, Frame{});
    } else {
      handler(TransportErrc::malformed_message, Frame{});
    }
  }

  // The end of reception: once, whatever ended it (a read error, close()); sends are refused
  // from now on, since the connection is gone.
  void stop(std::error_code ec) {
    {
      std::lock_guard lock(mutex);
      send_closed = true;
    }
    if (stopped) return;
    stopped = true;
    if (!destroyed && handler) handler(ec, Frame{});
  }

  // Everything queued goes out in one write: the queue's text is swapped, not copied.
  void write() {
    {
      std::lock_guard lock(mutex);
      if (send_closed || pending_frames == 0) {
        writing = false;
        return;
      }
      write_buffer.clear();
      std::swap(write_buffer, pending);
      pending_frames = 0;
    }
    asio::async_write(socket, asio::buffer(write_buffer),
                      [self = shared_from_this()](std::error_code ec, std::size_t) {
                        if (ec) {
                          std::lock_guard lock(self->mutex);
                          self->send_closed = true;  // the read side reports the cause
                          self->writing = false;
                          return;
                        }
                        self->write();
                      });
  }

  tcp::socket socket;
  socketcand::MessageSplitter splitter;
  std::array<char, 16384> buffer{};
  ReceiveHandler handler;
  std::string write_buffer;  // the write in flight (io thread)
  bool started = false;      // io-thread state from here on
  bool stopped = false;
  bool closed = false;
  bool destroyed = false;

  const std::size_t max_queued_frames;
  mutable std::mutex mutex;  // guards the send queue below
  std::string pending;
  std::size_t pending_frames = 0;
  bool writing = false;
  bool send_closed = false;
};

SocketcandClient::SocketcandClient(std::shared_ptr<State> state) : state_(std::move(state)) {}

SocketcandClient::~SocketcandClient() {
  state_->destroyed = true;
  state_->handler = nullptr;
  close();
}

std::unique_ptr<SocketcandClient> SocketcandClient::connect(asio::io_context& io,
                                                            const SocketcandClientOptions& options,
                                                            std::error_code& ec) {
  std::shared_ptr<State> state;
  std::string last_reply;
  ec = State::connect(io, options, state, last_reply);
  if (ec) return nullptr;
  return std::unique_ptr<SocketcandClient>(new SocketcandClient(std::move(state)));
}

std::unique_ptr<SocketcandClient> SocketcandClient::connect(
    asio::io_context& io, const SocketcandClientOptions& options) {
  std::shared_ptr<State> state;
  std::string last_reply;
  const auto ec = State::connect(io, options, state, last_reply);
  if (ec) {
    std::string what = "socketcand " + options.host + ":" + std::to_string(options.port) +
                       " channel " + options.channel;
    if (!last_reply.empty()) what += " (server said '" + last_reply + "')";
    throw std::system_error(ec, what);
  }
  return std::unique_ptr<SocketcandClient>(new SocketcandClient(std::move(state)));
}

// Formats before taking the lock; the lock covers only the queue, so send() from a simulator
// thread never waits for the network.
std::error_code SocketcandClient::send(const Frame& frame) {
  std::string text;
  if (const auto ec = socketcand::format_send(frame, text)) return ec;
  std::lock_guard lock(state_->mutex);
  if (state_->send_closed) return std::make_error_code(std::errc::not_connected);
  if (state_->pending_frames >= state_->max_queued_frames)
    return std::make_error_code(std::errc::no_buffer_space);
  state_->pending += text;
  ++state_->pending_frames;
  if (!state_->writing) {
    state_->writing = true;
    asio::post(state_->socket.get_executor(), [state = state_] { state->write(); });
  }
  return {};
}

void SocketcandClient::start_receive(ReceiveHandler handler) {
  if (state_->started || state_->closed) return;
  state_->started = true;
  state_->handler = std::move(handler);
  // Messages that arrived with the handshake's last reply come first.
  asio::post(state_->socket.get_executor(), [state = state_] {
    if (state->destroyed || state->closed) return;
    if (state->process_buffered()) state->read();
  });
}

void SocketcandClient::close() {
  if (state_->closed) return;
  state_->closed = true;
  {
    std::lock_guard lock(state_->mutex);
    state_->send_closed = true;
  }
  std::error_code ignored;
  state_->socket.close(ignored);
  // A receive loop that has not read yet (start_receive() posted, not run) still ends with
  // operation_aborted: stop() reports it once.
  if (state_->started) {
    asio::post(state_->socket.get_executor(), [state = state_] {
      if (!state->destroyed) state->stop(asio::error::operation_aborted);
    });
  }
}

std::size_t SocketcandClient::queued_frames() const {
  std::lock_guard lock(state_->mutex);
  return state_->pending_frames;
}

std::error_code SocketcandClient::State::connect(asio::io_context& io,
                                                 const SocketcandClientOptions& options,
                                                 std::shared_ptr<State>& state,
                                                 std::string& last_reply) {
  // The handshake runs on a private io_context: run_for() bounds it without a timer, and the
  // caller's io_context may be stopped, or run by this very thread.
  std::error_code ec;
  asio::io_context handshake_io;
  tcp::resolver resolver(handshake_io);
  const auto endpoints = resolver.resolve(options.host, std::to_string(options.port), ec);
  if (ec) return ec;
  tcp::socket socket(handshake_io);
  socketcand::MessageSplitter splitter;
  Handshake handshake(socket, splitter);
  handshake.run(endpoints, options.channel);
  handshake_io.run_for(options.timeout);
  if (!handshake.done) {
    socket.close(ec);
    handshake_io.restart();
    handshake_io.run();  // the aborted steps complete; nothing refers to the stack after this
    return std::make_error_code(std::errc::timed_out);
  }
  last_reply = handshake.last_reply;
  if (handshake.result) return handshake.result;

  // Move the connected socket onto the caller's io_context, with what was read past the ok.
  const auto protocol = socket.local_endpoint(ec).protocol();
  if (ec) return ec;
  const auto native = socket.release(ec);
  if (ec) return ec;
  state = std::make_shared<State>(io, options.max_queued_frames);
  state->socket.assign(protocol, native, ec);
  if (ec) {
    ::close(native);
    state.reset();
    return ec;
  }
  state->splitter = std::move(splitter);
  return {};
}

}  // namespace devices::can
