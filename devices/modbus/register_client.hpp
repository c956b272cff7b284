#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "devices/modbus/register_map.hpp"
#include "devices/modbus/transport.hpp"

namespace devices::modbus {

/// The values of several registers read together (one request per contiguous run).
class Snapshot {
 public:
  /// SI value of `reg` (which must have been read).
  double value(const Register& reg) const;
  /// Raw integer value of `reg`.
  std::int64_t raw(const Register& reg) const;
  /// A named bit of `reg` (from its `bits:`), or the state of a coil / discrete input when
  /// `bit_name` is empty.
  bool bit(const Register& reg, std::string_view bit_name = {}) const;

 private:
  friend class RegisterClient;
  struct Entry {
    const Register* reg;
    std::array<std::uint16_t, 2> words;
    int decimals;
  };
  const Entry& entry(const Register& reg) const;
  std::vector<Entry> entries_;
};

/// Typed access to a device's registers by name, through a Transport and a RegisterMap.
///
/// Values are SI (the codec converts them); a failure throws ModbusError, whose message names
/// the device, the register (name, table, address) and the Modbus exception or link error.
/// Reads and writes of several registers are grouped into one request per contiguous run of
/// addresses, since a device may refuse a request that touches an address it does not have.
class RegisterClient {
 public:
  /// \param device  the device's name for messages ("chamber")
  RegisterClient(Transport& transport, const RegisterMap& map, std::string device);

  /// The profile.
  const RegisterMap& map() const noexcept { return *map_; }
  /// The device's name.
  const std::string& device() const noexcept { return device_; }
  /// The register named `name`. \throws std::out_of_range.
  const Register& reg(std::string_view name) const { return map_->at(name); }

  /// Reads every register that other registers take their decimals from (Watlow's decimal
  /// point setting), so that later reads and writes scale by them. \throws ModbusError, also
  /// (value_out_of_range) for a setting outside 0..max_decimals (codec.hpp).
  void load_decimals();
  /// The implied decimals of `reg` (0 unless it has decimals_from).
  int decimals(const Register& reg) const;

  /// Reads a set of registers (any tables). \throws ModbusError.
  Snapshot read(std::span<const Register* const> regs);
  /// Reads one register's SI value. \throws ModbusError.
  double read_value(const Register& reg);
  /// Reads one register's raw integer value. \throws ModbusError.
  std::int64_t read_raw(const Register& reg);
  /// Reads a coil or discrete input. \throws ModbusError.
  bool read_bit(const Register& reg);

  /// Writes SI values to holding registers (one request per contiguous run).
  /// \throws ModbusError, or std::logic_error for a register that is not `access: rw`.
  void write(std::span<const std::pair<const Register*, double>> values);
  /// Writes one SI value. \throws as write().
  void write_value(const Register& reg, double value_si);
  /// Writes one raw integer value. \throws as write().
  void write_raw(const Register& reg, std::int64_t raw);
  /// Writes a coil. \throws as write().
  void write_bit(const Register& reg, bool on);

 private:
  [[noreturn]] void fail(std::error_code ec, const char* operation,
                         std::span<const Register* const> run) const;
  void write_words(std::span<const std::pair<const Register*, std::array<std::uint16_t, 2>>> run);

  Transport* transport_;
  const RegisterMap* map_;
  std::string device_;
  std::vector<std::pair<const Register*, int>> decimals_;
};

}  // namespace devices::modbus
