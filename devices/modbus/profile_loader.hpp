#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "devices/modbus/register_map.hpp"

namespace devices::modbus {

/// Loads and validates a device profile (configs/devices/*.yaml, format in
/// docs/device-profiles.md).
///
/// Refused, each with an InputError naming the file, the line and the key: YAML syntax errors,
/// unknown or missing keys, unknown tables, types, units, orders or access modes, a type that
/// does not fit its table, registers that overlap in a table (32-bit values take two), duplicate
/// names, `decimals_from` naming no integer register, bits outside the word, and a profile that
/// lacks a register, bit or value its kind's driver needs (docs/device-profiles.md).
RegisterMap load_profile(const std::filesystem::path& file);
/// The same from `text`, the content of `file` as already read (named in errors).
RegisterMap load_profile(const std::filesystem::path& file, const std::string& text);

/// The axis prefixes of the turntable profile: "outer", "middle", "inner".
std::span<const std::string_view> turntable_axes();

}  // namespace devices::modbus
