// The CAN transports: the in-host socket pair, SocketCAN (where the kernel has vcan), and
// socketcand (codec, server text byte for byte, client <-> server streams, python-can).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <net/if.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <unistd.h>

#include "devices/can/seqpacket_transport.hpp"
#include "devices/can/socketcan_transport.hpp"
#include "devices/can/socketcand_client.hpp"
#include "devices/can/socketcand_codec.hpp"
#include "devices/can/socketcand_server.hpp"

namespace {

using namespace std::chrono_literals;
using devices::can::Frame;
using devices::can::SeqpacketTransport;
using devices::can::SocketcandClient;
using devices::can::SocketcandServer;
using devices::can::TransportErrc;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// Helpers

// Frame number i of a deterministic mixed stream: standard and extended ids, every length, the
// index in the first bytes (so a loss or reorder shows), and with `fd` every third frame CAN FD.
Frame stream_frame(std::uint32_t i, bool fd) {
  Frame f;
  f.fd = fd && i % 3 == 0;
  f.raw.can_id = i % 2 == 0 ? (0x100 + i % 0x600) : ((0x10000 + i) & CAN_EFF_MASK) | CAN_EFF_FLAG;
  static constexpr std::uint8_t fd_lengths[] = {0, 1, 8, 12, 16, 20, 24, 32, 48, 64};
  f.raw.len = f.fd ? fd_lengths[i % 10] : static_cast<std::uint8_t>(i % 9);
  if (f.fd) f.raw.flags = CANFD_BRS;
  for (std::uint8_t k = 0; k < f.raw.len; ++k)
    f.raw.data[k] = static_cast<std::uint8_t>(k < 4 ? (i >> (8 * k)) : (i * 31 + k));
  return f;
}

// A frame as socketcand carries it: classic, no FD, ids and lengths varied.
Frame classic_frame(std::uint32_t i) {
  return stream_frame(i, false);
}

// Byte-exact comparison of the record a raw socket would carry.
bool same_record(const Frame& a, const Frame& b) {
  return a.fd == b.fd && std::memcmp(&a.raw, &b.raw, a.record_size()) == 0;
}

// Same id (flags included) and payload: what socketcand preserves of a classic frame.
bool same_id_and_data(const Frame& a, const Frame& b) {
  return a.raw.can_id == b.raw.can_id && a.raw.len == b.raw.len &&
         std::memcmp(a.raw.data, b.raw.data, a.raw.len) == 0;
}

// Runs `io` on this thread until `done()` or the limit; the work guard keeps run_one_for()
// waiting for completions instead of returning at once.
template <class Pred>
bool run_until(asio::io_context& io, Pred done, Clock::duration limit) {
  auto guard = asio::make_work_guard(io);
  const auto deadline = Clock::now() + limit;
  while (!done() && Clock::now() < deadline)
    io.run_one_for(10ms);
  return done();
}

// Waits for a condition that another thread (the io thread) makes true. Polling, because the
// state is inside the server; 1 ms steps cost nothing next to the limits.
template <class Pred>
bool wait_for(Pred done, Clock::duration limit) {
  const auto deadline = Clock::now() + limit;
  while (!done() && Clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  return done();
}

// Runs an io_context on a thread of its own. Declare it after the objects that live on that
// io_context, so it stops (and joins) before they are destroyed.
class IoThread {
 public:
  explicit IoThread(asio::io_context& io)
      : io_(io), guard_(asio::make_work_guard(io)), thread_([this] { io_.run(); }) {}
  ~IoThread() { stop(); }
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

  void stop() {
    if (!thread_.joinable()) return;
    guard_.reset();
    io_.stop();
    thread_.join();
  }

 private:
  asio::io_context& io_;
  asio::executor_work_guard<asio::io_context::executor_type> guard_;
  std::thread thread_;
};

// Everything a receive handler saw, thread-safe, with a wait.
struct Received {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<Frame> frames;
  std::vector<std::error_code> errors;  // record errors, in order
  std::error_code final_error;          // the error that ended reception
  bool ended = false;

  devices::can::Transport::ReceiveHandler handler() {
    return [this](std::error_code ec, const Frame& frame) {
      std::lock_guard lock(mutex);
      if (!ec) {
        frames.push_back(frame);
      } else if (devices::can::is_record_error(ec)) {
        errors.push_back(ec);
      } else {
        final_error = ec;
        ended = true;
      }
      changed.notify_all();
    };
  }

  std::size_t count() {
    std::lock_guard lock(mutex);
    return frames.size();
  }

  template <class Pred>
  bool wait(Pred pred, Clock::duration limit) {
    std::unique_lock lock(mutex);
    return changed.wait_for(lock, limit, [&] { return pred(*this); });
  }
};

// A plain blocking TCP client with a receive timeout: it sees the server's bytes exactly as
// they arrive, one recv() at a time.
class RawTcpClient {
 public:
  explicit RawTcpClient(std::uint16_t port, int receive_buffer = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (receive_buffer > 0)
      ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &receive_buffer, sizeof(receive_buffer));
    // A broken server fails the test after 5 s instead of hanging it.
    const timeval timeout{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(port);
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, static_cast<const sockaddr*>(static_cast<const void*>(&address)),
                           sizeof(address)) == 0;
  }
  ~RawTcpClient() { ::close(fd_); }
  RawTcpClient(const RawTcpClient&) = delete;
  RawTcpClient& operator=(const RawTcpClient&) = delete;

  bool connected() const { return connected_; }

  void send(const std::string& text) {
    ASSERT_EQ(::send(fd_, text.data(), text.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(text.size()));
  }

  // What one recv() returns ("" on end of file or timeout).
  std::string recv_once() {
    char buffer[4096];
    const ssize_t n = ::recv(fd_, buffer, sizeof(buffer), 0);
    return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
  }

  // Exactly n bytes, or fewer on end of file or timeout.
  std::string recv_exactly(std::size_t n) {
    std::string out;
    while (out.size() < n) {
      std::string part = recv_once();
      if (part.empty()) break;
      out += part;
    }
    return out;
  }

  // Greeting, open and rawmode, checking each reply arrives alone.
  void handshake() {
    ASSERT_EQ(recv_once(), "< hi >");
    send("< open can0 >");
    ASSERT_EQ(recv_once(), "< ok >");
    send("< rawmode >");
    ASSERT_EQ(recv_once(), "< ok >");
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
};

// A frame with explicit id, time stamp and data, for the text tests.
Frame text_frame(canid_t can_id, std::int64_t timestamp_ns, std::vector<std::uint8_t> data) {
  Frame f;
  f.raw.can_id = can_id;
  f.timestamp_ns = timestamp_ns;
  f.raw.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.raw.data);
  return f;
}

// ---------------------------------------------------------------------------------------------
// The in-host pair

TEST(SeqpacketPair, CarriesALongMixedStreamWithoutLossOrReorderByteExact) {
  // 200,000 frames, a third of them CAN FD: ~0.6 s at the ~350 k records/s of one record per
  // syscall (build-facts §3). The writer fills the socket buffer far faster than the reader
  // drains it, so it meets no_buffer_space and waits: flow control, never loss.
  constexpr std::uint32_t n = 200'000;
  asio::io_context io;
  auto pair = SeqpacketTransport::make_pair(io, io);
  std::uint32_t next = 0;
  std::uint32_t mismatches = 0;
  std::uint32_t errors = 0;
  std::uint32_t without_timestamp = 0;
  pair.b->start_receive([&](std::error_code ec, const Frame& frame) {
    if (ec) {
      ++errors;
      return;
    }
    if (!same_record(frame, stream_frame(next, true))) ++mismatches;
    if (frame.timestamp_ns <= 0) ++without_timestamp;
    ++next;
  });
  std::atomic<std::uint64_t> full{0};
  std::atomic<std::uint32_t> send_errors{0};
  std::jthread writer([&] {
    for (std::uint32_t i = 0; i < n;) {
      const auto ec = pair.a->send(stream_frame(i, true));
      if (!ec) {
        ++i;
      } else if (ec == std::errc::no_buffer_space) {
        ++full;
        if (pair.a->wait_send_ready(5s)) {
          ++send_errors;
          return;
        }
      } else {
        ++send_errors;
        return;
      }
    }
  });
  EXPECT_TRUE(run_until(
      io, [&] { return next + errors >= n || send_errors > 0; }, 120s));
  writer.join();
  EXPECT_EQ(send_errors, 0U);
  EXPECT_EQ(next, n);
  EXPECT_EQ(mismatches, 0U);
  EXPECT_EQ(errors, 0U);
  EXPECT_EQ(without_timestamp, 0U);  // SO_TIMESTAMPNS works on AF_UNIX sockets too
  std::printf("[          ] %u frames, sender found the buffer full %llu times\n", n,
              static_cast<unsigned long long>(full.load()));
}

// Writes one raw record of `size` bytes (a frame's bytes, zero-padded or cut) to `fd`.
void write_record(int fd, const Frame& frame, std::size_t size) {
  std::vector<unsigned char> bytes(std::max<std::size_t>(size, 1), 0);  // data() never null
  std::memcpy(bytes.data(), &frame.raw, std::min(size, sizeof(frame.raw)));
  ASSERT_EQ(::send(fd, bytes.data(), size, 0), static_cast<ssize_t>(size));
}

TEST(SeqpacketPair, ReportsOversizedTruncatedAndBadLengthRecordsWithoutShiftingFrames) {
  std::array<int, 2> fds{};
  ASSERT_FALSE(SeqpacketTransport::socket_pair(fds));
  asio::io_context io;
  SeqpacketTransport reader(io, fds[1]);  // adopts fds[1]; the test writes raw records to fds[0]
  Received got;
  reader.start_receive(got.handler());

  const Frame a = stream_frame(1, false);  // classic, 1 byte
  const Frame b = stream_frame(3, true);   // FD, 8 bytes
  const Frame c = stream_frame(8, false);  // classic, 8 bytes
  Frame bad_classic = c;
  bad_classic.raw.len = 9;  // > CAN_MAX_DLEN
  Frame bad_fd = b;
  bad_fd.raw.len = 65;  // > CANFD_MAX_DLEN
  write_record(fds[0], a, CAN_MTU);
  write_record(fds[0], a, 20);  // neither CAN_MTU nor CANFD_MTU
  write_record(fds[0], b, CANFD_MTU);
  write_record(fds[0], b, 100);  // longer than any record: truncated
  write_record(fds[0], a, 8);    // short
  write_record(fds[0], bad_classic, CAN_MTU);
  write_record(fds[0], bad_fd, CANFD_MTU);
  write_record(fds[0], a, 0);  // empty record, not the end of the stream
  write_record(fds[0], c, CAN_MTU);
  ::close(fds[0]);  // then the end of the stream

  ASSERT_TRUE(run_until(
      io, [&] { return got.ended; }, 10s));
  ASSERT_EQ(got.frames.size(), 3U);
  EXPECT_TRUE(same_record(got.frames[0], a));
  EXPECT_TRUE(same_record(got.frames[1], b));
  EXPECT_TRUE(same_record(got.frames[2], c));  // intact after six bad records: nothing shifted
  const std::vector<std::error_code> expected{
      TransportErrc::bad_record_size,  TransportErrc::truncated_record,
      TransportErrc::bad_record_size,  TransportErrc::bad_frame_length,
      TransportErrc::bad_frame_length, TransportErrc::bad_record_size};
  EXPECT_EQ(got.errors, expected);
  EXPECT_EQ(got.final_error, asio::error::eof);
}

TEST(SeqpacketPair, SendBatchSendsInOrderAndStopsAtTheFirstFrameItCannotCarry) {
  asio::io_context io;
  auto pair = SeqpacketTransport::make_pair(io, io, {.fd_frames = false});
  std::vector<Frame> batch;
  for (std::uint8_t i = 0; i < 100; ++i)
    batch.push_back(stream_frame(i, false));  // more than one sendmmsg chunk
  batch.push_back(stream_frame(102, true));   // FD: this transport carries classic only
  batch.push_back(stream_frame(101, false));
  std::error_code ec;
  EXPECT_EQ(pair.a->send_batch(batch, ec), 100U);
  EXPECT_EQ(ec, TransportErrc::fd_not_supported);
  Received got;
  pair.b->start_receive(got.handler());
  ASSERT_TRUE(run_until(
      io, [&] { return got.count() == 100; }, 10s));
  for (std::size_t i = 0; i < 100; ++i)
    EXPECT_TRUE(same_record(got.frames[i], batch[i])) << i;
}

TEST(SeqpacketPair, WithoutFdCarriesOnlyClassicRecords) {
  asio::io_context io;
  auto pair = SeqpacketTransport::make_pair(io, io, {.fd_frames = false});
  EXPECT_EQ(pair.a->send(stream_frame(3, true)), TransportErrc::fd_not_supported);
  Received got;
  pair.b->start_receive(got.handler());
  // An FD record sneaked past send() (a peer with FD on) is refused whole on receipt.
  write_record(pair.a->native_handle(), stream_frame(3, true), CANFD_MTU);
  EXPECT_FALSE(pair.a->send(stream_frame(1, false)));
  ASSERT_TRUE(run_until(
      io, [&] { return got.frames.size() + got.errors.size() == 2; }, 10s));
  EXPECT_EQ(got.errors, std::vector<std::error_code>{TransportErrc::bad_record_size});
  ASSERT_EQ(got.frames.size(), 1U);
  EXPECT_TRUE(same_record(got.frames[0], stream_frame(1, false)));
}

TEST(SeqpacketPair, FullBufferIsNoBufferSpaceNeverABlock) {
  asio::io_context io;
  auto pair = SeqpacketTransport::make_pair(io, io);
  // Nobody reads: the send buffer (212,992 bytes by default, ~770 bytes charged per record)
  // fills after a few hundred records; 1e6 is only a guard against a send that never fails.
  std::uint32_t sent = 0;
  std::error_code ec;
  while (sent < 1'000'000 && !(ec = pair.a->send(stream_frame(sent, false))))
    ++sent;
  EXPECT_EQ(ec, std::errc::no_buffer_space);
  EXPECT_GT(sent, 0U);
  EXPECT_LT(sent, 1'000'000U);
  EXPECT_EQ(pair.a->wait_send_ready(10ms), std::errc::timed_out);
  // Reading drains the buffer and the sender may go on.
  std::uint32_t read = 0;
  pair.b->start_receive([&](std::error_code e, const Frame&) { read += e ? 0 : 1; });
  EXPECT_TRUE(run_until(
      io, [&] { return read == sent; }, 10s));
  EXPECT_FALSE(pair.a->wait_send_ready(1s));
  EXPECT_FALSE(pair.a->send(stream_frame(0, false)));
}

TEST(SeqpacketPair, CloseEndsTheReceiveWithOperationAbortedAndRefusesSends) {
  asio::io_context io;
  auto pair = SeqpacketTransport::make_pair(io, io);
  Received got;
  pair.b->start_receive(got.handler());
  pair.b->close();
  ASSERT_TRUE(run_until(
      io, [&] { return got.ended; }, 10s));
  EXPECT_EQ(got.final_error, asio::error::operation_aborted);
  EXPECT_EQ(pair.b->send(stream_frame(0, false)), std::errc::bad_file_descriptor);
  EXPECT_EQ(pair.b->native_handle(), -1);
  // The other end now sees its peer gone.
  EXPECT_EQ(pair.a->send(stream_frame(0, false)), std::errc::broken_pipe);
}

// ---------------------------------------------------------------------------------------------
// SocketCAN

// Why the SocketCAN tests cannot run here, or "" when they can.
std::string why_no_vcan() {
  if (const auto ec = devices::can::SocketCanTransport::kernel_can_available())
    return "no kernel CAN (vcan) here: " + ec.message();
  if (::if_nametoindex("vcan0") == 0) {
    return "no kernel CAN (vcan) here: the kernel has CAN but no vcan0 (ip link add dev vcan0 "
           "type vcan && ip link set vcan0 up)";
  }
  return "";
}

TEST(SocketCan, OpenWithoutKernelCanIsAClearErrorNamingTheInterface) {
  if (!devices::can::SocketCanTransport::kernel_can_available())
    GTEST_SKIP() << "the kernel has CAN: this test checks the error of a kernel without it";
  asio::io_context io;
  const devices::can::SocketCanOptions options{.interface_name = "vcan0"};
  std::error_code ec;
  EXPECT_EQ(devices::can::SocketCanTransport::open(io, options, ec), nullptr);
  EXPECT_EQ(ec, TransportErrc::no_kernel_can);
  EXPECT_EQ(ec, std::errc::address_family_not_supported);
  try {
    devices::can::SocketCanTransport::open(io, options);
    ADD_FAILURE() << "open() did not throw";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("SocketCAN interface 'vcan0'"));
    EXPECT_THAT(e.what(), testing::HasSubstr("the kernel has no CAN"));
  }
}

TEST(SocketCan, UnknownInterfaceIsNoSuchInterface) {
  if (const auto ec = devices::can::SocketCanTransport::kernel_can_available())
    GTEST_SKIP() << "no kernel CAN (vcan) here: " << ec.message();
  asio::io_context io;
  std::error_code ec;
  EXPECT_EQ(devices::can::SocketCanTransport::open(io, {.interface_name = "nosuchcan7"}, ec),
            nullptr);
  EXPECT_EQ(ec, TransportErrc::no_such_interface);
  EXPECT_EQ(ec, std::errc::no_such_device);
}

TEST(SocketCan, RoundTripOnVcanWithFiltersFdAndKernelTimestamps) {
  if (const auto why = why_no_vcan(); !why.empty()) GTEST_SKIP() << why;
  asio::io_context io;
  using devices::can::SocketCanTransport;
  // The receiver takes standard id 0x123 and the extended ids 0x1ABCDE00..FF only.
  const std::vector<can_filter> filters{
      {0x123, CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_SFF_MASK},
      {0x1ABCDE00 | CAN_EFF_FLAG, CAN_EFF_FLAG | CAN_RTR_FLAG | (CAN_EFF_MASK & ~0xFFU)}};
  auto rx = SocketCanTransport::open(
      io, {.interface_name = "vcan0", .filters = filters, .fd_frames = true});
  auto tx = SocketCanTransport::open(io, {.interface_name = "vcan0", .fd_frames = true});
  EXPECT_EQ(rx->interface_name(), "vcan0");
  Received got;
  rx->start_receive(got.handler());

  const Frame filtered_out = text_frame(0x456, 0, {1, 2, 3});
  const Frame wanted = text_frame(0x123, 0, {0xDE, 0xAD, 0xBE, 0xEF});
  const Frame extended = text_frame(0x1ABCDE42 | CAN_EFF_FLAG, 0, {1, 2, 3, 4, 5, 6, 7, 8});
  Frame fd = text_frame(0x123, 0, {});
  fd.fd = true;
  fd.raw.len = 64;
  // Kernels with CAN XL (6.2 on) set CANFD_FDF on every FD frame they carry; setting it here too
  // keeps the round trip byte-exact on older and newer kernels alike.
  fd.raw.flags = CANFD_BRS | CANFD_FDF;
  for (int k = 0; k < 64; ++k)
    fd.raw.data[k] = static_cast<std::uint8_t>(k * 3);

  std::vector<Frame> expected{wanted, extended};
  ASSERT_FALSE(tx->send(filtered_out));
  ASSERT_FALSE(tx->send(wanted));
  ASSERT_FALSE(tx->send(extended));
  // vcan0 carries FD only when created with mtu 72; a classic vcan refuses it with EINVAL.
  const auto fd_ec = tx->send(fd);
  if (!fd_ec) {
    expected.push_back(fd);
  } else {
    EXPECT_EQ(fd_ec, std::errc::invalid_argument) << "vcan0 refused an FD frame oddly";
  }

  ASSERT_TRUE(run_until(
      io, [&] { return got.count() >= expected.size(); }, 10s));
  // Nothing else arrives: the filtered frame was sent first, so it would have come first.
  ASSERT_EQ(got.frames.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(same_record(got.frames[i], expected[i])) << "frame " << i;
    EXPECT_GT(got.frames[i].timestamp_ns, 0) << "no kernel timestamp on frame " << i;
  }
  EXPECT_TRUE(got.errors.empty());
  if (fd_ec) GTEST_SKIP() << "classic part passed; vcan0 has no CAN FD (mtu 16)";
}

// ---------------------------------------------------------------------------------------------
// socketcand: the text

TEST(SocketcandCodec, FormatsFramesExactlyAsTheDaemonsRawMode) {
  using devices::can::socketcand::format_frame;
  const auto text = [](const Frame& f) {
    std::string out;
    EXPECT_FALSE(format_frame(f, f.timestamp_ns, out));
    return out;
  };
  EXPECT_EQ(text(text_frame(0x123, 1'000'000'000, {0x11, 0x22})), "< frame 123 1.000000 1122 >");
  // No data: "%02X" prints nothing and " >" follows the time stamp's own space.
  EXPECT_EQ(text(text_frame(0x7FF, 4'000'000'000, {})), "< frame 7FF 4.000000  >");
  EXPECT_EQ(text(text_frame(0x1ABCDEF0 | CAN_EFF_FLAG, 12'345'678'901, {1, 2, 3, 4, 5, 6, 7, 8})),
            "< frame 1ABCDEF0 12.345678 0102030405060708 >");
  EXPECT_EQ(text(text_frame(0x5 | CAN_EFF_FLAG, 1000, {0xFF})), "< frame 00000005 0.000001 FF >");
  EXPECT_EQ(text(text_frame(0x005, 59'999'999'999, {0x0A})), "< frame 005 59.999999 0A >");

  std::string out;
  Frame fd = text_frame(0x123, 1, {1});
  fd.fd = true;
  EXPECT_EQ(format_frame(fd, 1, out), TransportErrc::fd_not_supported);
  EXPECT_EQ(format_frame(text_frame(0x123 | CAN_RTR_FLAG, 1, {}), 1, out),
            TransportErrc::unsupported_frame);
  EXPECT_EQ(format_frame(text_frame(0x123 | CAN_ERR_FLAG, 1, {}), 1, out),
            TransportErrc::unsupported_frame);
  EXPECT_TRUE(out.empty());
}

TEST(SocketcandCodec, FormatsSendCommandsAsTheDaemonParsesThem) {
  using devices::can::socketcand::format_send;
  std::string out;
  EXPECT_FALSE(format_send(text_frame(0x321, 0, {0x01, 0xAB, 0x0F}), out));
  EXPECT_EQ(out, "< send 321 3 01 AB 0F >");
  out.clear();
  EXPECT_FALSE(format_send(text_frame(0x1AAAAAAA | CAN_EFF_FLAG, 0, {0x01, 0xF1}), out));
  EXPECT_EQ(out, "< send 1AAAAAAA 2 01 F1 >");  // 8 digits: the daemon sets CAN_EFF_FLAG
  out.clear();
  EXPECT_FALSE(format_send(text_frame(0x7, 0, {}), out));
  EXPECT_EQ(out, "< send 007 0 >");
}

TEST(SocketcandCodec, ParsesTheDaemonsFramesAndTheDocumentedSpacedForm) {
  using devices::can::socketcand::parse_frame;
  Frame f;
  ASSERT_FALSE(parse_frame("< frame 123 1.000000 1122 >", f));
  EXPECT_TRUE(same_id_and_data(f, text_frame(0x123, 0, {0x11, 0x22})));
  EXPECT_EQ(f.timestamp_ns, 1'000'000'000);
  ASSERT_FALSE(parse_frame("< frame 7FF 4.000000  >", f));
  EXPECT_TRUE(same_id_and_data(f, text_frame(0x7FF, 0, {})));
  ASSERT_FALSE(parse_frame("< frame 7FF 4.000000 >", f));  // lenient reader, strict writer
  EXPECT_EQ(f.raw.len, 0);
  ASSERT_FALSE(parse_frame("< frame 1ABCDEF0 12.345678 0102030405060708 >", f));
  EXPECT_TRUE(
      same_id_and_data(f, text_frame(0x1ABCDEF0 | CAN_EFF_FLAG, 0, {1, 2, 3, 4, 5, 6, 7, 8})));
  EXPECT_EQ(f.timestamp_ns, 12'345'678'000);
  ASSERT_FALSE(parse_frame("< frame 123 23.424242 11 22 33 44 >", f));  // doc/protocol.md
  EXPECT_TRUE(same_id_and_data(f, text_frame(0x123, 0, {0x11, 0x22, 0x33, 0x44})));
  ASSERT_FALSE(parse_frame("< frame 123 1.5 ab >", f));
  EXPECT_EQ(f.timestamp_ns, 1'500'000'000);
}

TEST(SocketcandCodec, RejectsMalformedFramesAndSendsInsteadOfGuessing) {
  using devices::can::socketcand::parse_frame;
  using devices::can::socketcand::parse_send;
  const TransportErrc malformed = TransportErrc::malformed_message;
  Frame f;
  for (const char* bad :
       {"< frame 12G 1.000000 11 >", "< frame 123 1.000000 112 >", "< frame 800 1.000000 11 >",
        "< frame 123 1.000000 1122334455667788AA >", "< frame 123 1,000000 11 >", "< frame 123 >",
        "< frame 123 1.000000 1G >", "< frame 3FFFFFFFF 1.000000 11 >", "< frame 123 .5 11 >",
        "<frame 123 1.000000 11>", "< frames 123 1.000000 11 >"})
    EXPECT_EQ(parse_frame(bad, f), malformed) << bad;

  ASSERT_FALSE(parse_send("< send 321 3 1 ab f >", f));  // python-can's form
  EXPECT_TRUE(same_id_and_data(f, text_frame(0x321, 0, {0x01, 0xAB, 0x0F})));
  ASSERT_FALSE(parse_send("< send 1AAAAAAA 2 1 F1 >", f));
  EXPECT_TRUE(same_id_and_data(f, text_frame(0x1AAAAAAA | CAN_EFF_FLAG, 0, {0x01, 0xF1})));
  ASSERT_FALSE(parse_send("< send 123 0 >", f));
  EXPECT_EQ(f.raw.len, 0);
  for (const char* bad :
       {"< send 123 2 11 >", "< send 123 1 11 22 >", "< send 123 9 1 2 3 4 5 6 7 8 9 >",
        "< send 123 1 123 >", "< send 800 0 >", "< send 12X 0 >",
        "< send 123 A 1 2 3 4 5 6 7 8 9 0 >", "< send 123 >"})
    EXPECT_EQ(parse_send(bad, f), malformed) << bad;
}

TEST(SocketcandCodec, SplitterFindsMessagesAcrossSegmentsAndCountsGarbage) {
  devices::can::socketcand::MessageSplitter splitter;
  std::string message;
  bool garbage = false;
  splitter.append("< frame 123 1.0");
  EXPECT_FALSE(splitter.next(message, garbage));
  EXPECT_FALSE(garbage);
  splitter.append("00000 11 >< echo >junk< ok");
  ASSERT_TRUE(splitter.next(message, garbage));
  EXPECT_EQ(message, "< frame 123 1.000000 11 >");
  ASSERT_TRUE(splitter.next(message, garbage));
  EXPECT_EQ(message, "< echo >");
  EXPECT_FALSE(splitter.next(message, garbage));
  EXPECT_TRUE(garbage);  // "junk" went
  splitter.append(" >");
  ASSERT_TRUE(splitter.next(message, garbage));
  EXPECT_FALSE(garbage);
  EXPECT_EQ(message, "< ok >");
  // A message that never closes is dropped once it outgrows the daemon's buffer.
  splitter.append("<" + std::string(devices::can::socketcand::max_message_size, 'x'));
  EXPECT_FALSE(splitter.next(message, garbage));
  EXPECT_TRUE(garbage);
  EXPECT_EQ(splitter.buffered(), 0U);
}

// ---------------------------------------------------------------------------------------------
// socketcand: the server as a client sees it, byte for byte

TEST(SocketcandServer, SpeaksTheDaemonsExactTextByteForByte) {
  asio::io_context io;
  auto server = SocketcandServer::open(io, {});
  IoThread runner(io);
  RawTcpClient client(server->port());
  ASSERT_TRUE(client.connected());
  // Each reply arrives alone, as python-can's recv()-per-reply handshake needs.
  EXPECT_EQ(client.recv_once(), "< hi >");
  client.send("< open can0 >");
  EXPECT_EQ(client.recv_once(), "< ok >");
  client.send("< echo >");
  EXPECT_EQ(client.recv_once(), "< echo >");
  client.send("< subscribe 0 0 123 >");  // BCM, outside the subset
  EXPECT_EQ(client.recv_once(), "< error unknown command >");
  client.send("< rawmode >");
  EXPECT_EQ(client.recv_once(), "< ok >");
  client.send("< echo >");  // the first command after rawmode starts the frames at once
  EXPECT_EQ(client.recv_once(), "< echo >");
  ASSERT_EQ(server->streaming_clients(), 1U);

  std::string expected;
  for (const auto& [frame, text] : std::vector<std::pair<Frame, std::string>>{
           {text_frame(0x123, 1'000'000'000, {0x11, 0x22}), "< frame 123 1.000000 1122 >"},
           {text_frame(0x7FF, 4'000'000'000, {}), "< frame 7FF 4.000000  >"},
           {text_frame(0x1ABCDEF0 | CAN_EFF_FLAG, 12'345'678'901, {1, 2, 3, 4, 5, 6, 7, 8}),
            "< frame 1ABCDEF0 12.345678 0102030405060708 >"},
           {text_frame(0x5 | CAN_EFF_FLAG, 1000, {0xFF}), "< frame 00000005 0.000001 FF >"}}) {
    ASSERT_FALSE(server->broadcast(frame));
    expected += text;
  }
  Frame fd = text_frame(0x123, 1, {1});
  fd.fd = true;
  EXPECT_EQ(server->broadcast(fd), TransportErrc::fd_not_supported);
  EXPECT_EQ(server->broadcast(text_frame(0x123 | CAN_RTR_FLAG, 1, {})),
            TransportErrc::unsupported_frame);
  ASSERT_FALSE(server->broadcast(text_frame(0x005, 59'999'999'999, {0x0A})));
  expected += "< frame 005 59.999999 0A >";  // and nothing of the refused two in between
  EXPECT_EQ(client.recv_exactly(expected.size()), expected);

  client.send("< sendrtr 123 0 >");
  EXPECT_EQ(client.recv_once(), "< error unknown command >");
  EXPECT_EQ(server->counters().frames_broadcast, 5U);
  EXPECT_EQ(server->counters().frames_dropped, 0U);
  EXPECT_EQ(server->counters().command_errors, 2U);
}

TEST(SocketcandServer, RefusesAnUnknownBusAndEndsTheConnection) {
  asio::io_context io;
  auto server = SocketcandServer::open(io, {});
  IoThread runner(io);
  RawTcpClient client(server->port());
  ASSERT_EQ(client.recv_once(), "< hi >");
  client.send("< open can7 >");
  EXPECT_EQ(client.recv_once(), "< error could not open bus >");
  EXPECT_EQ(client.recv_once(), "");  // end of file, as the daemon's STATE_SHUTDOWN
}

TEST(SocketcandServer, HoldsFramesUntilTheClientHasReadTheRawmodeOk) {
  asio::io_context io;
  // A stream delay far longer than the test needs: only the client's next command ends it.
  auto server = SocketcandServer::open(io, {.stream_delay = 60s});
  IoThread runner(io);
  RawTcpClient client(server->port());
  ASSERT_EQ(client.recv_once(), "< hi >");
  client.send("< open can0 >");
  ASSERT_EQ(client.recv_once(), "< ok >");
  client.send("< rawmode >");
  // Broadcast until the server holds a frame for this client: then the client is in raw mode.
  const Frame frame = text_frame(0x123, 1'000'000'000, {0x11});
  ASSERT_TRUE(wait_for(
      [&] {
        const auto clients = server->clients();
        if (clients.size() == 1 && clients[0].frames_queued == 1) return true;
        EXPECT_FALSE(server->broadcast(frame));  // not queued while the client is in BCM mode
        return false;
      },
      5s));
  EXPECT_EQ(server->streaming_clients(), 0U);
  // One read gets the ok alone, though a frame is waiting (python-can's "< ok > expected!").
  EXPECT_EQ(client.recv_once(), "< ok >");
  client.send("< echo >");
  // Replies go before queued frames (and each in a write of its own).
  const std::string expected = "< echo >< frame 123 1.000000 11 >";
  EXPECT_EQ(client.recv_exactly(expected.size()), expected);
  EXPECT_EQ(server->streaming_clients(), 1U);
}

TEST(SocketcandServer, DeliversClientSendsAndReportsMalformedOnes) {
  asio::io_context io;
  Received got;
  auto server = SocketcandServer::open(io, {}, got.handler());
  IoThread runner(io);
  RawTcpClient client(server->port());
  client.handshake();
  client.send("< send 321 3 1 ab f >< send 123 2 11 >< fdsend 123 0 1 11 >");
  client.send("< send 1AAAAAAA 2 1 F1 >");
  ASSERT_TRUE(
      got.wait([](Received& r) { return r.frames.size() == 2 && r.errors.size() == 2; }, 10s));
  EXPECT_TRUE(same_id_and_data(got.frames[0], text_frame(0x321, 0, {0x01, 0xAB, 0x0F})));
  EXPECT_TRUE(
      same_id_and_data(got.frames[1], text_frame(0x1AAAAAAA | CAN_EFF_FLAG, 0, {0x01, 0xF1})));
  EXPECT_GT(got.frames[0].timestamp_ns, 0);
  const std::vector<std::error_code> expected{TransportErrc::malformed_message,
                                              TransportErrc::unsupported_message};
  EXPECT_EQ(got.errors, expected);
  EXPECT_EQ(client.recv_once(), "< error unknown command >");  // the fdsend; the bad send: none
  EXPECT_EQ(server->counters().frames_received, 2U);
}

TEST(SocketcandServer, SlowClientLosesCountedFramesWhileAnotherReceivesEverything) {
  // Per-client queue of 64 frames, 4 kB socket buffers (the kernel doubles them): the slow
  // client, which never reads after the handshake, can absorb its queue, one write in flight
  // and ~16 kB of buffers, i.e. about 64 + 64 + 16384 / 25 ≈ 790 frames of the ≥ 25-byte text;
  // the other 19,000-odd of the 20,000 must be dropped and counted, not block anything.
  constexpr std::uint32_t n = 20'000;
  asio::io_context io;
  auto server = SocketcandServer::open(
      io, {.max_queued_frames = 64, .stream_delay = 0ms, .socket_send_buffer = 4096});
  std::unique_ptr<SocketcandClient> fast;
  IoThread runner(io);
  RawTcpClient slow(server->port(), 4096);
  slow.handshake();
  fast = SocketcandClient::connect(io, {.port = server->port()});
  Received got;
  fast->start_receive(got.handler());
  ASSERT_TRUE(wait_for([&] { return server->streaming_clients() == 2; }, 5s));

  // Flow control on the fast client only: at most 32 frames ahead of what it has received,
  // half its queue, so it can never overflow.
  for (std::uint32_t i = 0; i < n; ++i) {
    ASSERT_TRUE(got.wait([&](Received& r) { return r.frames.size() + 32 > i; }, 10s));
    ASSERT_FALSE(server->broadcast(classic_frame(i)));
  }
  ASSERT_TRUE(got.wait([&](Received& r) { return r.frames.size() == n; }, 30s));
  std::uint32_t mismatches = 0;
  for (std::uint32_t i = 0; i < n; ++i)
    mismatches += same_id_and_data(got.frames[i], classic_frame(i)) ? 0 : 1;
  EXPECT_EQ(mismatches, 0U);
  EXPECT_TRUE(got.errors.empty());

  const auto clients = server->clients();
  ASSERT_EQ(clients.size(), 2U);
  std::uint64_t dropped = 0;
  for (const auto& c : clients) {
    if (c.frames_sent == n) {
      EXPECT_EQ(c.frames_dropped, 0U) << "fast client " << c.peer;
    } else {
      EXPECT_GT(c.frames_dropped, n - 1000) << "slow client " << c.peer;
      EXPECT_LE(c.frames_sent + c.frames_dropped + c.frames_queued, n);
    }
    dropped += c.frames_dropped;
  }
  EXPECT_EQ(server->counters().frames_dropped, dropped);
  EXPECT_GT(dropped, 0U);
}

// ---------------------------------------------------------------------------------------------
// socketcand: our client against our server

TEST(Socketcand, ClientAndServerCarryLongStreamsBothWaysWithoutLossOrReorder) {
  constexpr std::uint32_t n = 20'000;
  asio::io_context io;
  Received at_server;
  auto server = SocketcandServer::open(io, {}, at_server.handler());
  std::unique_ptr<SocketcandClient> client;
  IoThread runner(io);
  client = SocketcandClient::connect(io, {.port = server->port()});
  Received at_client;
  client->start_receive(at_client.handler());
  ASSERT_TRUE(wait_for([&] { return server->streaming_clients() == 1; }, 5s));

  // Server -> client, flow-controlled on what the client has received: at most 1024 frames
  // ahead, a quarter of the server's 4096-frame queue, so nothing can be dropped.
  for (std::uint32_t i = 0; i < n; ++i) {
    Frame f = classic_frame(i);
    f.timestamp_ns = 1'000'000'000 + std::int64_t{i} * 1000;  // whole µs: the text's resolution
    ASSERT_TRUE(at_client.wait([&](Received& r) { return r.frames.size() + 1024 > i; }, 10s));
    ASSERT_FALSE(server->broadcast(f));
  }
  // Client -> server at the same time as the tail of the above; a full client queue is waited
  // out (flow control), never a lost frame.
  std::uint64_t full = 0;
  for (std::uint32_t i = 0; i < n;) {
    const auto ec = client->send(classic_frame(n - 1 - i));
    if (!ec) {
      ++i;
      continue;
    }
    ASSERT_EQ(ec, std::errc::no_buffer_space);
    ++full;
    ASSERT_TRUE(wait_for([&] { return client->queued_frames() < 2048; }, 10s));
  }
  ASSERT_TRUE(at_client.wait([](Received& r) { return r.frames.size() == n; }, 30s));
  ASSERT_TRUE(at_server.wait([](Received& r) { return r.frames.size() == n; }, 30s));
  std::uint32_t bad_down = 0;
  std::uint32_t bad_up = 0;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Frame& f = at_client.frames[i];
    bad_down += same_id_and_data(f, classic_frame(i)) &&
                        f.timestamp_ns == 1'000'000'000 + std::int64_t{i} * 1000
                    ? 0
                    : 1;
    bad_up += same_id_and_data(at_server.frames[i], classic_frame(n - 1 - i)) ? 0 : 1;
  }
  EXPECT_EQ(bad_down, 0U);
  EXPECT_EQ(bad_up, 0U);
  EXPECT_TRUE(at_client.errors.empty());
  EXPECT_TRUE(at_server.errors.empty());
  EXPECT_EQ(server->counters().frames_dropped, 0U);
  std::printf("[          ] client queue found full %llu times\n",
              static_cast<unsigned long long>(full));
}

TEST(SocketcandClient, RefusesFdRtrAndErrorFrames) {
  asio::io_context io;
  auto server = SocketcandServer::open(io, {});
  std::unique_ptr<SocketcandClient> client;
  IoThread runner(io);
  client = SocketcandClient::connect(io, {.port = server->port()});
  Frame fd = text_frame(0x123, 0, {1});
  fd.fd = true;
  EXPECT_EQ(client->send(fd), TransportErrc::fd_not_supported);
  EXPECT_EQ(client->send(text_frame(0x123 | CAN_RTR_FLAG, 0, {})),
            TransportErrc::unsupported_frame);
  EXPECT_EQ(client->send(text_frame(0x123 | CAN_ERR_FLAG, 0, {})),
            TransportErrc::unsupported_frame);
  Frame long_classic = text_frame(0x123, 0, {});
  long_classic.raw.len = 9;
  EXPECT_EQ(client->send(long_classic), TransportErrc::bad_frame_length);
}

// A one-shot fake server on a raw listening socket: accepts, does the handshake, sends `text`,
// closes. For the client's handling of text our server never sends.
class FakeServer {
 public:
  explicit FakeServer(std::string text) : text_(std::move(text)) {
    listener_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    auto* any = static_cast<sockaddr*>(static_cast<void*>(&address));
    socklen_t length = sizeof(address);
    // Failures show as a connect error in the test.
    (void)::bind(listener_, any, length);
    (void)::listen(listener_, 1);
    (void)::getsockname(listener_, any, &length);
    port_ = ntohs(address.sin_port);
  }
  ~FakeServer() {
    if (thread_.joinable()) thread_.join();
    ::close(listener_);
  }
  FakeServer(const FakeServer&) = delete;
  FakeServer& operator=(const FakeServer&) = delete;

  std::uint16_t port() const { return port_; }

  // Serves one client on a thread: hi, ok to open, ok to rawmode plus `text` in one write.
  void serve() {
    thread_ = std::thread([this] {
      const int c = ::accept(listener_, nullptr, nullptr);
      if (c < 0) return;
      const timeval timeout{5, 0};
      ::setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
      char buffer[512];
      const auto say = [c](const std::string& s) { ::send(c, s.data(), s.size(), MSG_NOSIGNAL); };
      say("< hi >");
      (void)::recv(c, buffer, sizeof(buffer), 0);  // < open can0 >
      say("< ok >");
      (void)::recv(c, buffer, sizeof(buffer), 0);  // < rawmode >
      say("< ok >" + text_);
      (void)::recv(c, buffer, sizeof(buffer), 0);  // < echo >
      ::shutdown(c, SHUT_WR);
      (void)::recv(c, buffer, sizeof(buffer), 0);  // until the client closes
      ::close(c);
    });
  }

 private:
  std::string text_;
  int listener_ = -1;
  std::uint16_t port_ = 0;
  std::thread thread_;
};

TEST(SocketcandClient, ReportsEveryMessageThatIsNotAFrameAndKeepsReceiving) {
  FakeServer fake(
      "< frame 123 1.000000 1122 >"
      "< frame 12G 1.000000 11 >"   // bad id
      "< frame 123 1.000000 112 >"  // odd digit count
      "< error unknown command >"   // the server's complaint
      "< fdframe 123 00 1.000000 11 >"
      "garbage< frame 456 2.000000  >"
      "< frame 00000789 3.000000 11 22 33 >"
      "< echo >"  // consumed silently
      "< ok >");  // out of place
  fake.serve();
  asio::io_context io;
  auto client = SocketcandClient::connect(io, {.port = fake.port()});
  Received got;
  client->start_receive(got.handler());
  ASSERT_TRUE(run_until(
      io, [&] { return got.ended; }, 10s));
  ASSERT_EQ(got.frames.size(), 3U);
  EXPECT_TRUE(same_id_and_data(got.frames[0], text_frame(0x123, 0, {0x11, 0x22})));
  EXPECT_TRUE(same_id_and_data(got.frames[1], text_frame(0x456, 0, {})));
  EXPECT_TRUE(
      same_id_and_data(got.frames[2], text_frame(0x789 | CAN_EFF_FLAG, 0, {0x11, 0x22, 0x33})));
  EXPECT_EQ(got.frames[2].timestamp_ns, 3'000'000'000);
  const std::vector<std::error_code> expected{
      TransportErrc::malformed_message, TransportErrc::malformed_message,
      TransportErrc::server_error,      TransportErrc::unsupported_message,
      TransportErrc::malformed_message,   // the garbage before frame 456
      TransportErrc::malformed_message};  // the stray ok
  EXPECT_EQ(got.errors, expected);
  EXPECT_EQ(got.final_error, asio::error::eof);
  EXPECT_EQ(client->send(classic_frame(1)), std::errc::not_connected);
}

TEST(SocketcandClient, RefusedChannelIsAHandshakeErrorWithTheServersReply) {
  asio::io_context io;
  auto server = SocketcandServer::open(io, {});
  IoThread runner(io);
  std::error_code ec;
  EXPECT_EQ(SocketcandClient::connect(io, {.port = server->port(), .channel = "can1"}, ec),
            nullptr);
  EXPECT_EQ(ec, TransportErrc::handshake_failed);
  try {
    SocketcandClient::connect(io, {.port = server->port(), .channel = "can1"});
    ADD_FAILURE() << "connect() did not throw";
  } catch (const std::system_error& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("channel can1"));
    EXPECT_THAT(e.what(), testing::HasSubstr("< error could not open bus >"));
  }
}

TEST(SocketcandClient, SilentServerTimesOut) {
  // A listener that never accepts: the kernel completes the TCP connection from its backlog,
  // but no "< hi >" ever comes.
  const int listener = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  auto* any = static_cast<sockaddr*>(static_cast<void*>(&address));
  socklen_t length = sizeof(address);
  ASSERT_EQ(::bind(listener, any, length), 0);
  ASSERT_EQ(::listen(listener, 1), 0);
  ASSERT_EQ(::getsockname(listener, any, &length), 0);
  asio::io_context io;
  std::error_code ec;
  const auto start = Clock::now();
  EXPECT_EQ(SocketcandClient::connect(io, {.port = ntohs(address.sin_port), .timeout = 200ms}, ec),
            nullptr);
  EXPECT_EQ(ec, std::errc::timed_out);
  // The limit is the timeout plus scheduling: 5 s is only a bound against a hang.
  EXPECT_LT(Clock::now() - start, 5s);
  ::close(listener);
}

// ---------------------------------------------------------------------------------------------
// socketcand: python-can as a third-party client

TEST(SocketcandPython, PythonCanReceivesOurFramesAndItsFrameReachesOurServer) {
  if (::access(PYTHON3, X_OK) != 0) GTEST_SKIP() << PYTHON3 << " is not installed";
  if (std::system(PYTHON3 " -c 'import can' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "python-can is not installed for " << PYTHON3
                 << " (Debian python3-can; scripts/setup installs it)";
  }
  asio::io_context io;
  Received at_server;
  auto server = SocketcandServer::open(io, {}, at_server.handler());
  IoThread runner(io);

  constexpr int n = 500;
  const std::string command = std::string(PYTHON3) +
                              " " CAN_TEST_DIR "/socketcand_python_client.py 127.0.0.1 " +
                              std::to_string(server->port()) + " " + std::to_string(n) + " 30";
  FILE* python = ::popen(command.c_str(), "r");
  ASSERT_NE(python, nullptr);
  const auto read_line = [python] {
    std::string line;
    char buffer[65536];
    while (std::fgets(buffer, sizeof(buffer), python) != nullptr) {
      line += buffer;
      if (!line.empty() && line.back() == '\n') break;
    }
    return line;
  };
  const std::string ready = read_line();
  if (ready != "ready\n") {
    ::pclose(python);
    FAIL() << "python-can did not connect: " << ready;
  }
  // python-can's frame (it sends `< send 321 3 1 ab f >`) reaches the handler; it is also its
  // first command after rawmode, so frames flow to it from now on.
  ASSERT_TRUE(at_server.wait([](Received& r) { return !r.frames.empty(); }, 10s));
  EXPECT_TRUE(same_id_and_data(at_server.frames[0], text_frame(0x321, 0, {0x01, 0xAB, 0x0F})));
  ASSERT_TRUE(wait_for([&] { return server->streaming_clients() == 1; }, 5s));

  // Paced at 1 kHz, one write per frame as the daemon does: python-can's reader loses a
  // message split at its 1024-byte recv() boundary (build-facts §4), which pacing avoids.
  std::vector<Frame> sent;
  std::size_t text_bytes = 0;
  auto next = Clock::now();
  for (std::uint32_t i = 0; i < n; ++i) {
    const Frame f = classic_frame(i);  // includes empty payloads: the two-space rule
    ASSERT_FALSE(server->broadcast(f));
    sent.push_back(f);
    std::string text;
    (void)devices::can::socketcand::format_frame(f, 1, text);
    text_bytes += text.size();
    next += 1ms;
    std::this_thread::sleep_until(next);  // pacing for a third-party reader, not a wait
  }
  const std::string result = read_line();
  const int status = ::pclose(python);
  ASSERT_EQ(status, 0) << result;
  const auto json = nlohmann::json::parse(result);
  ASSERT_TRUE(json.contains("frames")) << result;

  // Every frame python-can got is one we sent, in order, byte for byte (its ids come back as
  // plain numbers: python-can marks every frame extended and keeps the value).
  std::size_t at = 0;
  std::size_t matched = 0;
  for (const auto& entry : json["frames"]) {
    const auto id = entry[0].get<std::uint32_t>();
    const auto data = entry[1].get<std::string>();
    bool found = false;
    for (; at < sent.size() && !found; ++at) {
      const Frame& f = sent[at];
      std::string hex;
      for (std::uint8_t k = 0; k < f.raw.len; ++k) {
        char two[3];
        std::snprintf(two, sizeof(two), "%02x", f.raw.data[k]);
        hex += two;
      }
      found = f.id() == id && hex == data;
    }
    ASSERT_TRUE(found) << "python-can received a frame we did not send in that order: " << id << " "
                       << data;
    ++matched;
  }
  // Paced, none should be lost. Should the Python process stall, its reader still loses at
  // most one message per 1024-byte recv() (the split one), so the loss is bounded by
  // text_bytes / 1024 + 1 whatever the scheduling; more would be our fault.
  const std::size_t lost = sent.size() - matched;
  EXPECT_LE(lost, text_bytes / 1024 + 1);
  if (lost > 0) {
    std::printf("[          ] python-can lost %zu of %zu frames (its recv-boundary bug)\n", lost,
                sent.size());
  }
}

}  // namespace
