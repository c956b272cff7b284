#include "devices/can/record_transport.hpp"

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <utility>

#include <asio/io_context.hpp>
#include <asio/posix/stream_descriptor.hpp>
#include <linux/sockios.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

namespace devices::can {

namespace {

// Records read per readiness notification before the loop yields to other handlers on the same
// io_context (a reader at 1 M frames/s must not starve a timer).
constexpr int records_per_wakeup = 64;

std::error_code errno_code(int e) {
  return {e, std::system_category()};
}

// The checks a raw CAN socket makes on a frame (len within the frame type's payload).
std::error_code check_frame(const Frame& frame, bool fd_frames) {
  if (frame.fd && !fd_frames) return TransportErrc::fd_not_supported;
  if (frame.raw.len > (frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN))
    return TransportErrc::bad_frame_length;
  return {};
}

}  // namespace

struct RecordTransport::State : std::enable_shared_from_this<State> {
  State(asio::io_context& io, int fd, Options opts) : descriptor(io), options(opts), send_fd(fd) {}

  // Outcome of one record of a batch.
  enum class Read { frame, record_error, stopped };

  void arm() {
    descriptor.async_wait(asio::posix::stream_descriptor::wait_read,
                          [self = shared_from_this()](std::error_code ec) { self->on_ready(ec); });
  }

  void on_ready(std::error_code ec) {
    if (destroyed) return;
    if (ec) {
      stop(ec);
      return;
    }
    std::error_code read_ec;
    const int n = read_batch(read_ec);
    if (n < 0) {
      stop(read_ec);
      return;
    }
    // At the end of a socket pair every further read gives 0 bytes, so a batch ends in a run of
    // empty records: where that run starts is the end, if the peer has closed.
    int end = n;
    while (end > 0 && msgs[end - 1].msg_len == 0)
      --end;
    const bool at_end = end < n && peer_closed();
    for (int i = 0; i < n; ++i) {
      Frame frame;
      std::error_code record_ec;
      if (decode(i, at_end && i >= end, frame, record_ec) == Read::stopped) {
        stop(record_ec);
        return;
      }
      handler(record_ec, frame);
      if (closed || destroyed) return;  // the handler closed the transport
    }
    arm();
  }

  // Up to records_per_wakeup records in one recvmmsg(): SEQPACKET and raw CAN sockets both keep
  // record boundaries, so each record is read whole or reported, never split or merged.
  // Returns the number read (0: none waiting), or -1 with `ec` when reception must stop.
  int read_batch(std::error_code& ec) {
    for (int i = 0; i < records_per_wakeup; ++i) {
      iov[i] = {&frames[i].raw, sizeof(frames[i].raw)};
      msgs[i] = {};
      msgs[i].msg_hdr.msg_iov = &iov[i];
      msgs[i].msg_hdr.msg_iovlen = 1;
      msgs[i].msg_hdr.msg_control = control[i];
      msgs[i].msg_hdr.msg_controllen = sizeof(control[i]);
    }
    int n = -1;
    do {
      n = ::recvmmsg(descriptor.native_handle(), msgs.data(), records_per_wakeup, MSG_DONTWAIT,
                     nullptr);
    } while (n < 0 && errno == EINTR);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
      ec = errno_code(errno);
      return -1;
    }
    return n;
  }

  // Checks record i of the last batch into `frame`; `end`: it is the end of the stream.
  Read decode(int i, bool end, Frame& frame, std::error_code& ec) {
    const msghdr& msg = msgs[i].msg_hdr;
    const unsigned n = msgs[i].msg_len;
    frame.raw = frames[i].raw;
    if (end) {
      ec = asio::error::eof;
      return Read::stopped;
    }
    if ((msg.msg_flags & MSG_TRUNC) != 0) {
      frame = Frame{};
      ec = TransportErrc::truncated_record;
      return Read::record_error;
    }
    if (n == CAN_MTU) {
      frame.fd = false;
    } else if (n == CANFD_MTU && options.fd_frames) {
      frame.fd = true;
    } else {
      frame = Frame{};
      ec = TransportErrc::bad_record_size;
      return Read::record_error;
    }
    if (frame.raw.len > (frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) {
      frame = Frame{};
      ec = TransportErrc::bad_frame_length;
      return Read::record_error;
    }
    for (const cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr;
         c = CMSG_NXTHDR(const_cast<msghdr*>(&msg), const_cast<cmsghdr*>(c))) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        frame.timestamp_ns = std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
      }
    }
    return Read::frame;
  }

  // A zero-length read is either an empty record or the end of a socket pair: the end is a
  // peer that closed (RDHUP) and nothing left queued (SIOCINQ sums the queue on SEQPACKET). An
  // empty record sent just before the close is indistinguishable from it. (A raw CAN socket
  // never gives either.)
  bool peer_closed() {
    const int fd = descriptor.native_handle();
    pollfd p{fd, POLLRDHUP, 0};
    if (::poll(&p, 1, 0) != 1 || (p.revents & (POLLRDHUP | POLLHUP)) == 0) return false;
    int queued = 0;
    return ::ioctl(fd, SIOCINQ, &queued) == 0 && queued == 0;
  }

  // The handler's final call; a transport being destroyed calls nobody.
  void stop(std::error_code ec) {
    if (stopped) return;
    stopped = true;
    if (!destroyed && handler) handler(ec, Frame{});
  }

  asio::posix::stream_descriptor descriptor;
  Options options;
  std::atomic<int> send_fd;  // what send() uses from other threads; -1 after close()
  // The receive batch (executor side).
  std::array<Frame, records_per_wakeup> frames{};
  std::array<iovec, records_per_wakeup> iov{};
  std::array<mmsghdr, records_per_wakeup> msgs{};
  alignas(cmsghdr) char control[records_per_wakeup][CMSG_SPACE(sizeof(timespec))]{};
  ReceiveHandler handler;
  bool started = false;    // executor-side state from here on
  bool stopped = false;    // the handler has had its final call
  bool closed = false;     // close() was called
  bool destroyed = false;  // the transport is gone: pending completions call nobody
};

// The descriptor is adopted before anything can throw, so it is closed on every path: by the
// catch below, or by the descriptor object once it holds it.
RecordTransport::RecordTransport(asio::io_context& io, int fd, Options options) {
  if (fd < 0) throw std::system_error(errno_code(EBADF), "CAN record transport");
  try {
    state_ = std::make_shared<State>(io, fd, options);
    state_->descriptor.assign(fd);
  } catch (...) {
    if (!state_ || !state_->descriptor.is_open()) ::close(fd);
    throw;
  }
  state_->descriptor.non_blocking(true);
  if (options.timestamps) {
    const int on = 1;
    // Best effort: a descriptor without kernel timestamps still carries frames.
    (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
  }
}

RecordTransport::~RecordTransport() {
  state_->destroyed = true;
  state_->handler = nullptr;
  close();
}

// MSG_DONTWAIT rather than O_NONBLOCK alone: the descriptor may be shared with another process
// (the pair's other end is often inherited) whose flags this must not depend on. MSG_NOSIGNAL:
// a closed peer is EPIPE, not a SIGPIPE that kills the bench.
std::error_code RecordTransport::send(const Frame& frame) {
  if (const auto ec = check_frame(frame, state_->options.fd_frames)) return ec;
  const int fd = state_->send_fd.load(std::memory_order_acquire);
  if (fd < 0) return std::make_error_code(std::errc::bad_file_descriptor);
  for (;;) {
    const ssize_t n = ::send(fd, &frame.raw, frame.record_size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(frame.record_size())) return {};
    if (n >= 0) return std::make_error_code(std::errc::message_size);  // never on these sockets
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)
      return std::make_error_code(std::errc::no_buffer_space);
    return errno_code(errno);
  }
}

std::size_t RecordTransport::send_batch(std::span<const Frame> frames, std::error_code& ec) {
  constexpr std::size_t chunk = 64;
  std::array<iovec, chunk> iov{};
  std::array<mmsghdr, chunk> msgs{};
  std::size_t sent = 0;
  while (sent < frames.size()) {
    ec.clear();
    const int fd = state_->send_fd.load(std::memory_order_acquire);
    if (fd < 0) {
      ec = std::make_error_code(std::errc::bad_file_descriptor);
      return sent;
    }
    // The records up to the first one the descriptor cannot carry (reported once those went).
    std::size_t ready = 0;
    std::error_code bad;
    for (; ready < std::min(chunk, frames.size() - sent); ++ready) {
      const Frame& f = frames[sent + ready];
      if ((bad = check_frame(f, state_->options.fd_frames))) break;
      // sendmmsg only reads the records: the const_cast never leads to a write.
      iov[ready] = {const_cast<canfd_frame*>(&f.raw), f.record_size()};
      msgs[ready] = {};
      msgs[ready].msg_hdr.msg_iov = &iov[ready];
      msgs[ready].msg_hdr.msg_iovlen = 1;
    }
    if (ready == 0) {
      ec = bad;
      return sent;
    }
    const int r =
        ::sendmmsg(fd, msgs.data(), static_cast<unsigned>(ready), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (r < 0) {
      if (errno == EINTR) continue;
      ec = (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS)
               ? std::make_error_code(std::errc::no_buffer_space)
               : errno_code(errno);
      return sent;
    }
    sent += static_cast<std::size_t>(r);
    if (static_cast<std::size_t>(r) < ready) {
      ec = std::make_error_code(std::errc::no_buffer_space);
      return sent;
    }
  }
  ec.clear();
  return sent;
}

void RecordTransport::start_receive(ReceiveHandler handler) {
  if (state_->started || state_->closed) return;
  state_->started = true;
  state_->handler = std::move(handler);
  state_->arm();
}

void RecordTransport::close() {
  if (state_->closed) return;
  state_->closed = true;
  state_->send_fd.store(-1, std::memory_order_release);
  std::error_code ignored;
  // Cancels the pending wait: its completion (operation_aborted) reaches the handler.
  state_->descriptor.close(ignored);
}

std::error_code RecordTransport::wait_send_ready(std::chrono::milliseconds timeout) {
  const int fd = state_->send_fd.load(std::memory_order_acquire);
  if (fd < 0) return std::make_error_code(std::errc::bad_file_descriptor);
  pollfd p{fd, POLLOUT, 0};
  int r = -1;
  do {
    r = ::poll(&p, 1, static_cast<int>(timeout.count()));
  } while (r < 0 && errno == EINTR);
  if (r < 0) return errno_code(errno);
  if (r == 0) return std::make_error_code(std::errc::timed_out);
  if ((p.revents & (POLLHUP | POLLERR)) != 0) return std::make_error_code(std::errc::broken_pipe);
  return {};
}

int RecordTransport::native_handle() const noexcept {
  return state_->send_fd.load(std::memory_order_acquire);
}

}  // namespace devices::can
