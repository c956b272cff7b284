#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <system_error>

#include "devices/modbus/register_map.hpp"

/// The sans-I/O codec: typed values to and from 16-bit register words, by the register's type,
/// scale and word/byte order, and the request header a Modbus server must look at. No sockets,
/// no libmodbus: tests feed it words and bytes directly.
namespace devices::modbus {

/// Raw integer value of an integer register's words (sign-extended for int16/int32).
/// `words` holds width() registers as they came off the wire (uint16 in host order).
std::int64_t decode_raw(const Register& reg, std::span<const std::uint16_t> words) noexcept;

/// SI value of a register's words: raw * factor() / 10^decimals (float32: the float * factor).
double decode(const Register& reg, std::span<const std::uint16_t> words, int decimals = 0) noexcept;

/// The most implied decimals a decimal point register may give: a 16-bit count has at most
/// five digits (the Watlow F4 offers 0-3).
inline constexpr int max_decimals = 5;

/// The implied decimals of a decimal point register's raw value (`decimals_from`). \return
/// nullopt outside [0, max_decimals]: such a setting would scale every reading wrongly, from
/// 10^309 on to 0 whatever the count.
std::optional<int> decimals_of(std::int64_t raw) noexcept;

/// Words of an SI value: the inverse of decode(), rounded to the nearest count.
/// \return Errc::value_out_of_range if the count does not fit the type (or is not finite).
std::error_code encode(const Register& reg, double value_si, std::span<std::uint16_t> words,
                       int decimals = 0) noexcept;

/// Words of a raw integer value. \return Errc::value_out_of_range if it does not fit.
std::error_code encode_raw(const Register& reg, std::int64_t raw,
                           std::span<std::uint16_t> words) noexcept;

/// What a request asks for, from its PDU (function code onwards).
struct Request {
  std::uint8_t function = 0;  ///< Modbus function code
  Table table = Table::holding_register;
  std::uint16_t address = 0;  ///< first address
  std::uint16_t count = 0;    ///< number of registers or bits
  bool write = false;         ///< whether it changes the server's data
};

/// Parses the PDU of a request for the eight data functions (01-06, 15, 16).
/// \return nullopt for any other function code or a PDU too short for its function.
std::optional<Request> parse_request(std::span<const std::uint8_t> pdu) noexcept;

}  // namespace devices::modbus
