// The IMU frame decoder (devices::can::ImuDecoder), fed any sequence of frames. The input is
// binary: a framing byte (bit 0: CAN FD, bit 1: 29-bit ids; base id 0x100), then frames, each a
// header byte (bits 0-2: id offset from the base, 5-7 being other nodes; bit 3: FD frame; bit 4:
// extended id; bit 5: restart the decoder first), a length byte (taken modulo 65, or 9 for a
// classic frame) and the payload. What the decoder must keep whatever comes (imu_decoder.hpp):
// samples in strictly increasing counter order, finite values, and every frame counted once.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "devices/can/imu_decoder.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  devices::can::ImuFraming framing;
  framing.fd = (data[0] & 1U) != 0;
  framing.extended = (data[0] & 2U) != 0;
  devices::can::ImuDecoder decoder(framing, 200.0);
  std::uint64_t fed = 0;
  bool have_last = false;
  std::uint64_t last_counter = 0;
  std::size_t at = 1;
  while (at + 2 <= size) {
    const std::uint8_t header = data[at];
    const bool fd = (header & 8U) != 0;
    const std::size_t len = data[at + 1] % (fd ? CANFD_MAX_DLEN + 1 : CAN_MAX_DLEN + 1);
    at += 2;
    devices::can::Frame frame;
    frame.fd = fd;
    frame.raw.can_id = framing.base_id + (header & 7U);
    if ((header & 16U) != 0) frame.raw.can_id |= CAN_EFF_FLAG;
    frame.raw.len = static_cast<std::uint8_t>(len);
    const std::size_t copied = std::min(len, size - at);
    std::memcpy(frame.raw.data, data + at, copied);
    at += copied;
    if ((header & 32U) != 0) {
      decoder.restart();
      have_last = false;
    }
    ++fed;
    if (const auto s = decoder.feed(frame)) {
      if (have_last && s->counter <= last_counter) __builtin_trap();
      have_last = true;
      last_counter = s->counter;
      if (!std::isfinite(s->sample.t_s) || !s->sample.dtheta.allFinite() ||
          !s->sample.dv.allFinite() || !std::isfinite(s->sample.temp_c)) {
        __builtin_trap();
      }
    }
  }
  const devices::can::DecodeCounts& c = decoder.counts();
  if (c.frames + c.unknown_ids != fed) __builtin_trap();
  return 0;
}
