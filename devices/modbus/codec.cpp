#include "devices/modbus/codec.hpp"

#include <bit>
#include <cmath>
#include <limits>

#include "devices/modbus/error.hpp"

namespace devices::modbus {
namespace {

std::uint16_t swap_bytes(std::uint16_t w) noexcept {
  return static_cast<std::uint16_t>((w << 8) | (w >> 8));
}

// The words in the register's order -> one host-order 16- or 32-bit pattern.
std::uint32_t gather(const Register& reg, std::span<const std::uint16_t> words) noexcept {
  auto word = [&](std::size_t i) {
    return reg.byte_order == ByteOrder::low_first ? swap_bytes(words[i]) : words[i];
  };
  if (reg.width() == 1) return word(0);
  const std::uint32_t first = word(0);
  const std::uint32_t second = word(1);
  return reg.word_order == WordOrder::high_first ? (first << 16) | second : (second << 16) | first;
}

void scatter(const Register& reg, std::uint32_t pattern, std::span<std::uint16_t> words) noexcept {
  auto put = [&](std::size_t i, std::uint32_t w) {
    const auto w16 = static_cast<std::uint16_t>(w & 0xFFFFu);
    words[i] = reg.byte_order == ByteOrder::low_first ? swap_bytes(w16) : w16;
  };
  if (reg.width() == 1) {
    put(0, pattern);
    return;
  }
  const std::uint32_t high = pattern >> 16;
  const std::uint32_t low = pattern & 0xFFFFu;
  put(0, reg.word_order == WordOrder::high_first ? high : low);
  put(1, reg.word_order == WordOrder::high_first ? low : high);
}

double pow10(int decimals) noexcept {
  return std::pow(10.0, decimals);
}

}  // namespace

std::int64_t decode_raw(const Register& reg, std::span<const std::uint16_t> words) noexcept {
  const std::uint32_t p = gather(reg, words);
  switch (reg.type) {
    case ValueType::boolean:
      return p != 0 ? 1 : 0;
    case ValueType::int16:
      return static_cast<std::int16_t>(static_cast<std::uint16_t>(p));
    case ValueType::uint16:
      return static_cast<std::uint16_t>(p);
    case ValueType::int32:
      return static_cast<std::int32_t>(p);
    case ValueType::uint32:
      return p;
    case ValueType::float32:
      return std::llround(std::bit_cast<float>(p));
  }
  return 0;
}

double decode(const Register& reg, std::span<const std::uint16_t> words, int decimals) noexcept {
  if (reg.type == ValueType::float32) {
    return static_cast<double>(std::bit_cast<float>(gather(reg, words))) * reg.factor();
  }
  return static_cast<double>(decode_raw(reg, words)) * reg.factor() / pow10(decimals);
}

std::optional<int> decimals_of(std::int64_t raw) noexcept {
  if (raw < 0 || raw > max_decimals) return std::nullopt;
  return static_cast<int>(raw);
}

std::error_code encode_raw(const Register& reg, std::int64_t raw,
                           std::span<std::uint16_t> words) noexcept {
  std::int64_t lo = 0;
  std::int64_t hi = 0;
  switch (reg.type) {
    case ValueType::boolean:
      lo = 0, hi = 1;
      break;
    case ValueType::int16:
      lo = std::numeric_limits<std::int16_t>::min(), hi = std::numeric_limits<std::int16_t>::max();
      break;
    case ValueType::uint16:
      lo = 0, hi = std::numeric_limits<std::uint16_t>::max();
      break;
    case ValueType::int32:
      lo = std::numeric_limits<std::int32_t>::min(), hi = std::numeric_limits<std::int32_t>::max();
      break;
    case ValueType::uint32:
      lo = 0, hi = std::numeric_limits<std::uint32_t>::max();
      break;
    case ValueType::float32: {
      scatter(reg, std::bit_cast<std::uint32_t>(static_cast<float>(raw)), words);
      return {};
    }
  }
  if (raw < lo || raw > hi) return Errc::value_out_of_range;
  scatter(reg, static_cast<std::uint32_t>(raw), words);
  return {};
}

std::error_code encode(const Register& reg, double value_si, std::span<std::uint16_t> words,
                       int decimals) noexcept {
  if (!std::isfinite(value_si)) return Errc::value_out_of_range;
  if (reg.type == ValueType::float32) {
    const double v = value_si / reg.factor();
    if (!(std::fabs(v) <= static_cast<double>(std::numeric_limits<float>::max()))) {
      return Errc::value_out_of_range;
    }
    scatter(reg, std::bit_cast<std::uint32_t>(static_cast<float>(v)), words);
    return {};
  }
  const double counts = std::round(value_si / reg.factor() * pow10(decimals));
  // Beyond +-2^53 a double no longer holds every integer; no register type gets near.
  if (!(std::fabs(counts) < 9.0e15)) return Errc::value_out_of_range;
  return encode_raw(reg, static_cast<std::int64_t>(counts), words);
}

std::optional<Request> parse_request(std::span<const std::uint8_t> pdu) noexcept {
  if (pdu.size() < 5) return std::nullopt;
  Request r;
  r.function = pdu[0];
  r.address = static_cast<std::uint16_t>((pdu[1] << 8) | pdu[2]);
  const auto field = static_cast<std::uint16_t>((pdu[3] << 8) | pdu[4]);
  switch (r.function) {
    case 0x01:
      r.table = Table::coil, r.count = field;
      break;
    case 0x02:
      r.table = Table::discrete_input, r.count = field;
      break;
    case 0x03:
      r.table = Table::holding_register, r.count = field;
      break;
    case 0x04:
      r.table = Table::input_register, r.count = field;
      break;
    case 0x05:
      r.table = Table::coil, r.count = 1, r.write = true;
      break;
    case 0x06:
      r.table = Table::holding_register, r.count = 1, r.write = true;
      break;
    case 0x0F:
      r.table = Table::coil, r.count = field, r.write = true;
      break;
    case 0x10:
      r.table = Table::holding_register, r.count = field, r.write = true;
      break;
    default:
      return std::nullopt;
  }
  return r;
}

}  // namespace devices::modbus
