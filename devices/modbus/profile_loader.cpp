#include "devices/modbus/profile_loader.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <map>
#include <string>
#include <vector>

#include "alignment/units.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "devices/text_file.hpp"

namespace devices::modbus {
namespace {

using config::YamlNode;

constexpr std::array<std::string_view, 3> axis_names{"outer", "middle", "inner"};

// What a turntable driver reads and writes, per axis and for the whole table.
constexpr std::array<std::string_view, 18> axis_registers{
    "controlword",      "mode",
    "target_position",  "target_velocity",
    "profile_velocity", "profile_acceleration",
    "position_window",  "position_window_time",
    "statusword",       "mode_display",
    "actual_position",  "actual_velocity",
    "error_code",       "min_position",
    "max_position",     "max_velocity",
    "max_acceleration", "axis_flags"};
constexpr std::array<std::string_view, 3> table_registers{"heartbeat", "watchdog_timeout",
                                                          "system_status"};
constexpr std::array<std::string_view, 2> chamber_registers{"temperature", "set_point"};

// Named bits and values the drivers look up, by register name (after the axis prefix).
struct Needs {
  std::string_view reg;
  std::vector<std::string_view> bits;
  std::vector<std::string_view> values;
};
const std::vector<Needs>& needs(std::string_view kind) {
  static const std::vector<Needs> turntable{
      {"statusword",
       {"operation_enabled", "fault", "moving", "target_reached", "internal_limit",
        "interlock_open", "watchdog_expired"},
       {}},
      {"controlword",
       {"switch_on", "enable_voltage", "quick_stop", "enable_operation", "new_set_point",
        "fault_reset", "halt"},
       {}},
      {"mode", {}, {"off", "position", "rate", "abort"}},
      {"mode_display", {}, {"off", "position", "rate", "abort"}},
      {"axis_flags", {"continuous"}, {}},
      {"system_status", {"interlock_closed", "watchdog_expired"}, {}}};
  static const std::vector<Needs> chamber{
      {"ramp_action", {}, {"off", "startup", "set_point", "both"}},
      {"ramp_scale", {}, {"per_minute", "per_hour"}},
      {"units", {}, {"celsius", "fahrenheit"}}};
  static const std::vector<Needs> none;
  if (kind == "turntable") return turntable;
  if (kind == "chamber") return chamber;
  return none;
}

const std::vector<std::string>& required_names(std::string_view kind) {
  static const std::vector<std::string> turntable = [] {
    std::vector<std::string> names(table_registers.begin(), table_registers.end());
    for (const std::string_view axis : axis_names) {
      for (const std::string_view r : axis_registers) {
        names.push_back(std::string(axis) + "." + std::string(r));
      }
    }
    return names;
  }();
  static const std::vector<std::string> chamber(chamber_registers.begin(), chamber_registers.end());
  static const std::vector<std::string> none;
  if (kind == "turntable") return turntable;
  if (kind == "chamber") return chamber;
  return none;
}

Table parse_table(const YamlNode& n) {
  const std::string t = n.as_string();
  if (t == "coil") return Table::coil;
  if (t == "discrete_input") return Table::discrete_input;
  if (t == "input") return Table::input_register;
  if (t == "holding") return Table::holding_register;
  n.fail("unknown table '" + t + "' (known: coil, discrete_input, input, holding)");
}

ValueType parse_type(const YamlNode& n) {
  static const std::map<std::string, ValueType, std::less<>> types{
      {"bool", ValueType::boolean}, {"int16", ValueType::int16},   {"uint16", ValueType::uint16},
      {"int32", ValueType::int32},  {"uint32", ValueType::uint32}, {"float32", ValueType::float32}};
  const std::string t = n.as_string();
  const auto it = types.find(t);
  if (it == types.end()) {
    n.fail("unknown type '" + t + "' (known: bool, int16, uint16, int32, uint32, float32)");
  }
  return it->second;
}

WordOrder parse_word_order(const YamlNode& n) {
  const std::string t = n.as_string();
  if (t == "high_first") return WordOrder::high_first;
  if (t == "low_first") return WordOrder::low_first;
  n.fail("unknown word order '" + t + "' (known: high_first, low_first)");
}

ByteOrder parse_byte_order(const YamlNode& n) {
  const std::string t = n.as_string();
  if (t == "high_first") return ByteOrder::high_first;
  if (t == "low_first") return ByteOrder::low_first;
  n.fail("unknown byte order '" + t + "' (known: high_first, low_first)");
}

Access parse_access(const YamlNode& n) {
  const std::string t = n.as_string();
  if (t == "ro") return Access::read_only;
  if (t == "rw") return Access::read_write;
  if (t == "setup") return Access::setup;
  n.fail("unknown access '" + t + "' (known: ro, rw, setup)");
}

// SI per unit of the units a profile may use (docs/device-profiles.md "Units").
double parse_unit(const YamlNode& n) {
  using alignment::deg;
  static const std::map<std::string, double, std::less<>> units{
      {"", 1.0},     {"1", 1.0},        {"deg", deg}, {"deg/s", deg}, {"deg/s^2", deg},
      {"degC", 1.0}, {"degC/min", 1.0}, {"s", 1.0},   {"ms", 1e-3},   {"%", 0.01}};
  const std::string t = n.as_string();
  const auto it = units.find(t);
  if (it == units.end()) {
    n.fail("unknown unit '" + t + "' (known: 1, deg, deg/s, deg/s^2, degC, degC/min, s, ms, %)");
  }
  return it->second;
}

bool valid_name(std::string_view s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return std::islower(static_cast<unsigned char>(c)) ||
           std::isdigit(static_cast<unsigned char>(c)) || c == '_' || c == '.';
  });
}

Register parse_register(const YamlNode& n, WordOrder word_order, ByteOrder byte_order) {
  n.allow_only({"name", "table", "address", "type", "scale", "unit", "access", "decimals_from",
                "default", "values", "bits", "word_order", "byte_order", "description", "source"});
  Register r;
  r.line = n.line();
  r.name = n["name"].as_string();
  if (!valid_name(r.name)) n["name"].fail("'" + r.name + "' is not a register name (a-z 0-9 _ .)");
  r.table = parse_table(n["table"]);
  r.address = static_cast<std::uint16_t>(n["address"].as_int(0, 65535));
  const bool bit_table = r.table == Table::coil || r.table == Table::discrete_input;
  if (bit_table) {
    r.type = ValueType::boolean;
    if (const auto t = n.optional("type"); t && parse_type(*t) != ValueType::boolean) {
      t->fail("a " + std::string(to_string(r.table)) + " holds a bool");
    }
  } else {
    r.type = parse_type(n["type"]);
    if (r.type == ValueType::boolean) n["type"].fail("a register holds a number, not a bool");
  }
  if (r.address + r.width() > 65536) n["address"].fail("the value runs past address 65535");
  r.word_order = word_order;
  r.byte_order = byte_order;
  if (const auto w = n.optional("word_order")) r.word_order = parse_word_order(*w);
  if (const auto b = n.optional("byte_order")) r.byte_order = parse_byte_order(*b);
  if (const auto s = n.optional("scale")) {
    r.scale = s->as_double();
    if (r.scale == 0.0) s->fail("a scale of 0 would lose every value");
  }
  if (const auto u = n.optional("unit")) {
    r.unit = u->as_string();
    r.unit_factor = parse_unit(*u);
  }
  // Input registers and discrete inputs are read-only by definition; the writable tables
  // must say who writes them, since a wrong guess could wear a controller's EEPROM.
  const bool read_only_table = r.table == Table::input_register || r.table == Table::discrete_input;
  if (read_only_table) {
    if (const auto a = n.optional("access"); a && parse_access(*a) != Access::read_only) {
      a->fail(std::string("a ") + to_string(r.table) + " is read-only");
    }
  } else {
    r.access = parse_access(n["access"]);
  }
  if (const auto d = n.optional("decimals_from")) r.decimals_from = d->as_string();
  if (const auto d = n.optional("default")) r.initial = d->as_double();
  if (const auto v = n.optional("values")) {
    for (const auto& [symbol, raw] : v->entries()) {
      r.values.emplace_back(symbol, raw.as_int(-2147483648LL, 4294967295LL));
    }
  }
  if (const auto b = n.optional("bits")) {
    const int word_bits = static_cast<int>(16 * r.width());
    for (const auto& [symbol, index] : b->entries()) {
      if (bit_table || r.type == ValueType::float32) index.fail("only integer registers have bits");
      const auto i = static_cast<int>(index.as_int(0, word_bits - 1));
      for (const auto& [other, j] : r.bits) {
        if (j == i) index.fail("bit " + std::to_string(i) + " is already named '" + other + "'");
      }
      r.bits.emplace_back(symbol, i);
    }
  }
  if (const auto d = n.optional("description")) r.description = d->as_string();
  if (const auto s = n.optional("source")) r.source = s->as_string();
  return r;
}

void check_overlaps(const std::vector<Register>& regs, const std::vector<YamlNode>& nodes) {
  for (std::size_t i = 0; i < regs.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      const Register& a = regs[i];
      const Register& b = regs[j];
      if (a.name == b.name) nodes[i]["name"].fail("duplicate register name '" + a.name + "'");
      if (a.table != b.table) continue;
      const unsigned a_end = a.address + a.width();
      const unsigned b_end = b.address + b.width();
      if (a.address < b_end && b.address < a_end) {
        nodes[i]["address"].fail(a.name + " (" + to_string(a.table) + " " +
                                 std::to_string(a.address) + ", " + std::to_string(a.width()) +
                                 " word(s)) overlaps " + b.name + " (" + std::to_string(b.address) +
                                 ", line " + std::to_string(b.line) + ")");
      }
    }
  }
}

}  // namespace

std::span<const std::string_view> turntable_axes() {
  return axis_names;
}

RegisterMap load_profile(const std::filesystem::path& file) {
  return load_profile(file, read_text_file(file));
}

RegisterMap load_profile(const std::filesystem::path& file, const std::string& text) {
  const YamlNode root = config::parse_yaml(file.string(), text);
  root.allow_only({"profile", "kind", "description", "word_order", "byte_order", "registers"});
  RegisterMap map;
  map.file = file.string();
  map.name = root["profile"].as_string();
  map.kind = root["kind"].as_string();
  if (map.kind != "turntable" && map.kind != "chamber" && map.kind != "power_switch") {
    root["kind"].fail("unknown kind " + root["kind"].shown(map.kind) +
                      " (known: turntable, chamber, power_switch)");
  }
  if (const auto d = root.optional("description")) map.description = d->as_string();
  WordOrder word_order = WordOrder::high_first;
  ByteOrder byte_order = ByteOrder::high_first;
  if (const auto w = root.optional("word_order")) word_order = parse_word_order(*w);
  if (const auto b = root.optional("byte_order")) byte_order = parse_byte_order(*b);

  const YamlNode list = root["registers"];
  const std::vector<YamlNode> nodes = list.items();
  if (nodes.empty()) list.fail("a profile needs at least one register");
  for (const YamlNode& n : nodes)
    map.registers.push_back(parse_register(n, word_order, byte_order));
  check_overlaps(map.registers, nodes);

  for (std::size_t i = 0; i < map.registers.size(); ++i) {
    const Register& r = map.registers[i];
    if (r.decimals_from.empty()) continue;
    const Register* d = map.find(r.decimals_from);
    if (d == nullptr || (d->type != ValueType::int16 && d->type != ValueType::uint16)) {
      nodes[i]["decimals_from"].fail("'" + r.decimals_from + "' is not a 16-bit integer register");
    }
  }
  for (const std::string& name : required_names(map.kind)) {
    if (map.find(name) == nullptr) {
      list.fail("a " + map.kind + " profile needs the register '" + name + "'");
    }
  }
  for (const Needs& need : needs(map.kind)) {
    for (const Register& r : map.registers) {
      const std::size_t dot = r.name.rfind('.');
      const std::string_view base = dot == std::string::npos
                                        ? std::string_view(r.name)
                                        : std::string_view(r.name).substr(dot + 1);
      if (base != need.reg) continue;
      const std::size_t i = static_cast<std::size_t>(&r - map.registers.data());
      for (const std::string_view b : need.bits) {
        if (!r.bit(b)) nodes[i].fail(r.name + " needs the bit '" + std::string(b) + "' in bits:");
      }
      for (const std::string_view v : need.values) {
        if (!r.value_of(v))
          nodes[i].fail(r.name + " needs the value '" + std::string(v) + "' in values:");
      }
    }
  }
  if (map.kind == "power_switch" &&
      std::none_of(map.registers.begin(), map.registers.end(),
                   [](const Register& r) { return r.table == Table::coil; })) {
    list.fail("a power_switch profile needs at least one coil");
  }
  return map;
}

}  // namespace devices::modbus
