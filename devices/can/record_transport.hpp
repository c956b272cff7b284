#pragma once

#include <chrono>
#include <memory>

#include "devices/can/transport.hpp"
#include "devices/can/transport_error.hpp"

namespace asio {
class io_context;
}

namespace devices::can {

/// A Transport over one file descriptor that carries the records of a raw CAN socket: one
/// struct can_frame (CAN_MTU bytes) or struct canfd_frame (CANFD_MTU bytes) per read and write.
///
/// SocketCanTransport (a real raw CAN socket) and SeqpacketTransport (an AF_UNIX SOCK_SEQPACKET
/// end, which keeps record boundaries the same way) are this class with their own opening.
///
/// Receiving: a record of any other size, a truncated one (MSG_TRUNC) or a frame whose len is out
/// of range is reported to the handler as a record error (is_record_error()) and reception goes
/// on: the next record is read whole, so a bad record never shifts a frame. Timestamps come from
/// the kernel (SO_TIMESTAMPNS, CLOCK_REALTIME) where the socket supports them.
///
/// Threading: the handler runs on the io_context's threads. send() and wait_send_ready() may be
/// called from any thread, concurrently with reception; close() and destruction must not run
/// concurrently with them or with the io_context (call them on its thread, or while it is not
/// running). Destruction drops a pending receive silently; close() completes it with
/// operation_aborted.
class RecordTransport : public Transport {
 public:
  /// What the descriptor carries.
  struct Options {
    /// Carry CAN FD records (CANFD_MTU) besides classic ones, as a raw socket with
    /// CAN_RAW_FD_FRAMES does. When false a CANFD_MTU record is a bad_record_size error and an
    /// FD frame to send is refused (fd_not_supported).
    bool fd_frames = true;
    /// Ask the kernel for receive timestamps (SO_TIMESTAMPNS); Frame::timestamp_ns stays 0
    /// when the socket does not give them.
    bool timestamps = true;
  };

  /// Adopts `fd` (closed on destruction, also when this throws) and makes it non-blocking.
  /// \throws std::system_error when the descriptor cannot be registered with the io_context
  RecordTransport(asio::io_context& io, int fd, Options options);
  ~RecordTransport() override;
  RecordTransport(const RecordTransport&) = delete;
  RecordTransport& operator=(const RecordTransport&) = delete;

  /// Writes one record without blocking: a full socket buffer gives std::errc::no_buffer_space
  /// (the caller counts it or waits with wait_send_ready()); a frame the descriptor cannot carry
  /// gives fd_not_supported or bad_frame_length; after close(), bad_file_descriptor.
  std::error_code send(const Frame& frame) override;

  /// As send(), many records per system call (sendmmsg): what a simulator producing bursts
  /// uses, as the per-call cost dominates on a virtual machine.
  std::size_t send_batch(std::span<const Frame> frames, std::error_code& ec) override;

  /// Starts the receive loop (once); see the class comment for record errors. Ends with the
  /// handler called once with the error that stopped it (end_of_file when the peer of a
  /// socket pair closed, operation_aborted after close()).
  void start_receive(ReceiveHandler handler) override;

  /// Closes the descriptor; a pending receive completes with operation_aborted.
  void close() override;

  /// Blocks the calling thread (never the io_context's) until a send would find room, or the
  /// timeout passes (std::errc::timed_out). For producers that prefer flow control to drops.
  std::error_code wait_send_ready(std::chrono::milliseconds timeout);

  /// The descriptor, or -1 after close(): for socket options the class does not cover.
  int native_handle() const noexcept;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace devices::can
