#include "devices/can/imu_protocol.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace devices::can {
namespace {

constexpr int field_bits = 28;
constexpr std::int32_t field_max = (1 << (field_bits - 1)) - 1;
constexpr std::int32_t field_min = -(1 << (field_bits - 1));

/// CRC-16/CCITT-FALSE tables for four bytes a step ("slicing"), built at compile time:
/// crc_tables[0] is the classic byte table, crc_tables[j][v] the CRC of byte v followed by j zero
/// bytes, from a zero register.
constexpr std::array<std::array<std::uint16_t, 256>, 4> crc_tables = [] {
  std::array<std::array<std::uint16_t, 256>, 4> t{};
  for (int i = 0; i < 256; ++i) {
    auto c = static_cast<std::uint16_t>(i << 8);
    for (int b = 0; b < 8; ++b) {
      c = static_cast<std::uint16_t>((c & 0x8000) != 0 ? (c << 1) ^ 0x1021 : c << 1);
    }
    t[0][static_cast<std::size_t>(i)] = c;
  }
  for (std::size_t j = 1; j < t.size(); ++j) {
    for (std::size_t i = 0; i < 256; ++i) {
      const std::uint16_t c = t[j - 1][i];
      t[j][i] = static_cast<std::uint16_t>((c << 8) ^ t[0][c >> 8]);
    }
  }
  return t;
}();

std::uint64_t load_le(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i)
    v = (v << 8) | p[i];
  return v;
}

void store_le(std::uint64_t v, std::uint8_t* p) {
  for (int i = 0; i < 8; ++i)
    p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// Two signed 28-bit fields after the sequence byte of one 8-byte block (bits 8-35, 36-63).
void put_pair(std::uint8_t* block, std::uint8_t seq, std::int32_t a, std::int32_t b) {
  const std::uint64_t mask = (std::uint64_t{1} << field_bits) - 1;
  const std::uint64_t v = seq | ((static_cast<std::uint64_t>(a) & mask) << 8) |
                          ((static_cast<std::uint64_t>(b) & mask) << 36);
  store_le(v, block);
}

std::int32_t sign_extend(std::uint64_t raw) {
  const auto v = static_cast<std::int32_t>(raw & ((1u << field_bits) - 1));
  return (v & (1 << (field_bits - 1))) != 0 ? v - (1 << field_bits) : v;
}

}  // namespace

// Four bytes a step, their table lookups independent of each other, where a byte at a time
// chains thirty lookups one after the other: every sample is checked twice on a simulated bench
// (sent and received), and a re-analysis once more. Linearity makes it the same CRC: the register
// meets the step's first two bytes, and every byte's share is its table's entry.
std::uint16_t sample_crc(const std::uint8_t* block) {
  static_assert((sample_bytes - 2) % 4 == 2, "seven steps of four bytes, then two");
  const auto& t = crc_tables;
  std::uint16_t crc = 0xFFFF;
  std::size_t i = 0;
  for (; i + 4 <= sample_bytes - 2; i += 4) {
    const auto x = static_cast<std::uint16_t>(crc ^ ((block[i] << 8) | block[i + 1]));
    crc = static_cast<std::uint16_t>(t[3][x >> 8] ^ t[2][x & 0xFF] ^ t[1][block[i + 2]] ^
                                     t[0][block[i + 3]]);
  }
  // The last two of the thirty.
  const auto x = static_cast<std::uint16_t>(crc ^ ((block[i] << 8) | block[i + 1]));
  return static_cast<std::uint16_t>(t[1][x >> 8] ^ t[0][x & 0xFF]);
}

std::array<std::uint8_t, sample_bytes> pack(const RawImuSample& s) {
  // Block layout (little-endian bit numbering, as the DBC says): every 8-byte block starts
  // with the counter's low byte; blocks 0-2 hold the increments, block 3 the rest.
  std::array<std::uint8_t, sample_bytes> b{};
  const auto seq = static_cast<std::uint8_t>(s.counter & 0xFF);
  put_pair(&b[0], seq, s.dtheta[0], s.dtheta[1]);
  put_pair(&b[8], seq, s.dtheta[2], s.dv[0]);
  put_pair(&b[16], seq, s.dv[1], s.dv[2]);
  b[24] = seq;
  b[25] = static_cast<std::uint8_t>(s.counter >> 8);
  b[26] = static_cast<std::uint8_t>(s.counter >> 16);
  const auto temp = static_cast<std::uint16_t>(s.temp);
  b[27] = static_cast<std::uint8_t>(temp);
  b[28] = static_cast<std::uint8_t>(temp >> 8);
  b[29] = s.status;
  const std::uint16_t crc = sample_crc(b.data());
  b[30] = static_cast<std::uint8_t>(crc);
  b[31] = static_cast<std::uint8_t>(crc >> 8);
  return b;
}

std::optional<RawImuSample> unpack(const std::uint8_t* b) {
  const auto crc = static_cast<std::uint16_t>(b[30] | (b[31] << 8));
  if (crc != sample_crc(b)) return std::nullopt;
  RawImuSample s;
  const std::uint64_t w0 = load_le(&b[0]);
  const std::uint64_t w1 = load_le(&b[8]);
  const std::uint64_t w2 = load_le(&b[16]);
  s.dtheta = {sign_extend(w0 >> 8), sign_extend(w0 >> 36), sign_extend(w1 >> 8)};
  s.dv = {sign_extend(w1 >> 36), sign_extend(w2 >> 8), sign_extend(w2 >> 36)};
  s.counter = static_cast<std::uint32_t>(b[24] | (b[25] << 8) | (b[26] << 16));
  s.temp = static_cast<std::int16_t>(static_cast<std::uint16_t>(b[27] | (b[28] << 8)));
  s.status = b[29];
  return s;
}

SampleFrames encode(const RawImuSample& s, const ImuFraming& framing) {
  const auto block = pack(s);
  const canid_t flags = framing.extended ? CAN_EFF_FLAG : 0;
  SampleFrames out;
  if (framing.fd) {
    Frame& f = out.frames[0];
    f.fd = true;
    f.raw.can_id = (framing.base_id + fd_frame_offset) | flags;
    f.raw.len = static_cast<std::uint8_t>(sample_bytes);
    std::memcpy(f.raw.data, block.data(), sample_bytes);
    out.count = 1;
    return out;
  }
  for (int i = 0; i < frames_per_sample; ++i) {
    Frame& f = out.frames[static_cast<std::size_t>(i)];
    f.raw.can_id = (framing.base_id + static_cast<canid_t>(i)) | flags;
    f.raw.len = 8;
    std::memcpy(f.raw.data, &block[8 * static_cast<std::size_t>(i)], 8);
  }
  out.count = frames_per_sample;
  return out;
}

RawImuSample IncrementQuantizer::next(const alignment::ImuSample& s, std::uint32_t counter,
                                      std::uint8_t status) {
  RawImuSample r;
  r.counter = counter % counter_modulus;
  r.status = status;
  auto field = [this](std::size_t k, double value_lsb) {
    const double wanted = value_lsb + residual_[k];
    const double sent = std::clamp(std::round(wanted), double{field_min}, double{field_max});
    // Carry what rounding left, not what saturation cut off.
    residual_[k] = std::abs(wanted - sent) <= 1.0 ? wanted - sent : 0.0;
    return static_cast<std::int32_t>(sent);
  };
  for (std::size_t k = 0; k < 3; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    r.dtheta[k] = field(k, s.dtheta(i) / imu_lsb::dtheta_rad);
    r.dv[k] = field(k + 3, s.dv(i) / imu_lsb::dv_mps);
  }
  r.temp = static_cast<std::int16_t>(
      std::clamp(std::round(s.temp_c / imu_lsb::temp_c), -32768.0, 32767.0));
  return r;
}

alignment::ImuSample to_physical(const RawImuSample& s, std::uint64_t counter_unwrapped,
                                 double interval_s) {
  alignment::ImuSample p;
  p.t_s = static_cast<double>(counter_unwrapped) * interval_s;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    p.dtheta(i) = s.dtheta[k] * imu_lsb::dtheta_rad;
    p.dv(i) = s.dv[k] * imu_lsb::dv_mps;
  }
  p.temp_c = s.temp * imu_lsb::temp_c;
  return p;
}

}  // namespace devices::can
