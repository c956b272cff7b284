#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <span>
#include <system_error>

#include <linux/can.h>

/// CAN transports: SocketCAN for real buses, and userspace ones for machines without kernel CAN,
/// all carrying the kernel's own records (struct can_frame / struct canfd_frame).
namespace devices::can {

/// One frame as a raw CAN socket carries it. A classic frame uses the first CAN_MTU bytes of
/// `raw` (the layout of struct can_frame) and `fd` is false; a CAN FD frame uses all of it.
struct Frame {
  canfd_frame raw{};
  bool fd = false;
  /// Receive time from the transport (kernel time stamp where available), 0 when unknown [ns].
  /// Informational only: the IMU's sample counter is the time base of every alignment.
  std::int64_t timestamp_ns = 0;

  /// The CAN identifier without the EFF/RTR/ERR flags.
  canid_t id() const {
    return raw.can_id & ((raw.can_id & CAN_EFF_FLAG) ? CAN_EFF_MASK : CAN_SFF_MASK);
  }
  /// Size of the record on a raw socket: CAN_MTU or CANFD_MTU.
  std::size_t record_size() const { return fd ? CANFD_MTU : CAN_MTU; }
};

/// A CAN transport: frames out, frames in, one frame per receive completion.
class Transport {
 public:
  /// Called once per received frame, or with an error (then `frame` is unspecified).
  using ReceiveHandler = std::function<void(std::error_code, const Frame&)>;

  virtual ~Transport() = default;

  /// Sends one frame. Never blocks for long: a full transport is an error (no_buffer_space).
  virtual std::error_code send(const Frame& frame) = 0;

  /// Sends frames in order until one fails: returns how many went, with `ec` set to the
  /// failure (cleared when all went). A transport that can hand the kernel many records at
  /// once overrides it; this one sends them one by one.
  virtual std::size_t send_batch(std::span<const Frame> frames, std::error_code& ec) {
    ec.clear();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if ((ec = send(frames[i]))) return i;
    }
    return frames.size();
  }

  /// Starts receiving: the handler is called for every frame on the transport's executor until
  /// close() or an error that ends reception. A bad record (wrong size, truncated, malformed:
  /// is_record_error()) is reported, discarded whole, and reception goes on. Call once.
  virtual void start_receive(ReceiveHandler handler) = 0;

  /// Stops sending and receiving; pending receives complete with operation_aborted.
  virtual void close() = 0;
};

}  // namespace devices::can
