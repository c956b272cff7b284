// The Modbus codec (devices/modbus/codec.hpp): the words of a reply decoded as the drivers do,
// for every register of the shipped profiles and for every type and order, and the request
// header a simulator parses. The input: a register byte (below 0x80: a shipped register, by
// index; otherwise bits 0-2 the type, bit 3 the word order, bit 4 the byte order), two words
// of the reply, two words of the register it takes its decimals from, then a request PDU.
//
// What must hold: a value decoded from an integer register encodes back to the same words
// (the bench writes back what it read, e.g. a set point), a boolean decodes to 0 or 1, and a
// parsed request is one of the eight data functions.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "devices/modbus/codec.hpp"
#include "devices/modbus/profile_loader.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

namespace modbus = devices::modbus;

struct Profiles {
  std::vector<modbus::RegisterMap> maps;
  std::vector<std::pair<const modbus::RegisterMap*, const modbus::Register*>> registers;

  Profiles() {
    for (const char* name :
         {"chamber-watlow-f4", "chamber-watlow-f4t", "power-relay", "turntable-3axis"}) {
      maps.push_back(modbus::load_profile(fuzz::source_dir() / "configs/devices" /
                                          (std::string(name) + ".yaml")));
    }
    for (const modbus::RegisterMap& m : maps) {
      for (const modbus::Register& r : m.registers)
        registers.emplace_back(&m, &r);
    }
  }
};

std::uint16_t word_at(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Profiles profiles;
  constexpr std::size_t header = 9;
  if (size < header) return 0;
  modbus::Register synthetic;
  const modbus::Register* reg = &synthetic;
  const modbus::RegisterMap* map = nullptr;
  if (data[0] < 0x80) {
    const auto& [m, r] = profiles.registers[data[0] % profiles.registers.size()];
    map = m;
    reg = r;
  } else {
    synthetic.type = static_cast<modbus::ValueType>((data[0] & 7U) % 6U);
    synthetic.word_order =
        (data[0] & 8U) != 0 ? modbus::WordOrder::low_first : modbus::WordOrder::high_first;
    synthetic.byte_order =
        (data[0] & 16U) != 0 ? modbus::ByteOrder::low_first : modbus::ByteOrder::high_first;
  }
  const std::array<std::uint16_t, 2> words{word_at(data + 1), word_at(data + 3)};
  const std::span<const std::uint16_t> reply = std::span(words).first(reg->width());
  int decimals = 0;
  if (map != nullptr && !reg->decimals_from.empty()) {
    const modbus::Register& from = map->at(reg->decimals_from);
    const std::array<std::uint16_t, 2> d{word_at(data + 5), word_at(data + 7)};
    // As RegisterClient::load_decimals: a setting out of range refuses the device.
    const auto setting =
        modbus::decimals_of(modbus::decode_raw(from, std::span(d).first(from.width())));
    if (!setting) return 0;
    decimals = *setting;
  }

  const std::int64_t raw = modbus::decode_raw(*reg, reply);
  const double value = modbus::decode(*reg, reply, decimals);
  if (reg->type == modbus::ValueType::boolean) {
    if (raw != 0 && raw != 1) __builtin_trap();
  } else if (reg->type != modbus::ValueType::float32) {
    std::array<std::uint16_t, 2> back{};
    const std::span<std::uint16_t> out = std::span(back).first(reg->width());
    if (modbus::encode_raw(*reg, raw, out) || !std::equal(out.begin(), out.end(), reply.begin())) {
      __builtin_trap();
    }
    back = {};
    if (modbus::encode(*reg, value, out, decimals) ||
        !std::equal(out.begin(), out.end(), reply.begin())) {
      __builtin_trap();
    }
  }

  if (const auto request = modbus::parse_request(std::span(data + header, size - header))) {
    constexpr std::array<std::uint8_t, 8> functions{0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F, 0x10};
    if (std::find(functions.begin(), functions.end(), request->function) == functions.end()) {
      __builtin_trap();
    }
  }
  return 0;
}
