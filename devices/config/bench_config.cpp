#include "devices/config/bench_config.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "alignment/units.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "devices/modbus/profile_loader.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"

namespace devices::config {
namespace {

using SourceMap = std::map<std::string, std::string>;

using alignment::deg;

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

DeviceConfig load_device(const YamlNode& n, const std::string& name, const std::string& kind,
                         const std::filesystem::path& dir,
                         std::initializer_list<std::string_view> extra_keys,
                         std::map<std::string, std::string>& sources, const SourceMap* stored) {
  std::vector<std::string_view> keys{
      "profile",          "endpoint",   "unit",          "retries", "response_timeout_ms",
      "poll_interval_ms", "backoff_ms", "backoff_max_ms"};
  keys.insert(keys.end(), extra_keys.begin(), extra_keys.end());
  if (!n.is_map()) n.fail("expected a map");
  for (const auto& [key, value] : n.entries()) {
    if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
      std::string known;
      for (const std::string_view k : keys)
        known += (known.empty() ? "" : ", ") + std::string(k);
      value.fail("unknown key (known: " + known + ")");
    }
  }
  DeviceConfig d;
  d.name = name;
  const YamlNode profile = n["profile"];
  const std::string p = profile.as_string();
  const bool is_path = p.find('/') != std::string::npos || p.ends_with(".yaml");
  d.profile_file = is_path ? dir / p : dir / "devices" / (p + ".yaml");
  std::string text;
  if (stored != nullptr) {
    const auto found = stored->find(d.profile_file.string());
    if (found == stored->end()) profile.fail("no stored text of " + d.profile_file.string());
    text = found->second;
  } else {
    if (!std::filesystem::exists(d.profile_file)) {
      profile.fail("no profile file " + d.profile_file.string());
    }
    text = read_text_file(d.profile_file);
  }
  d.profile = modbus::load_profile(d.profile_file, text);
  sources[d.profile_file.string()] = std::move(text);
  if (d.profile.kind != kind) {
    profile.fail("profile " + d.profile.name + " is for a " + d.profile.kind + ", not a " + kind);
  }
  if (!is_path && d.profile.name != p) {
    profile.fail(d.profile_file.string() + " calls itself '" + d.profile.name + "'");
  }
  const YamlNode endpoint = n["endpoint"];
  try {
    d.endpoint = modbus::parse_endpoint(endpoint.as_string());
  } catch (const std::invalid_argument& e) {
    endpoint.fail(std::string("bad endpoint: ") + e.what());
  }
  if (const auto u = n.optional("unit")) {
    const auto unit = static_cast<int>(u->as_int(0, 255));
    if (d.endpoint.unit_given && d.endpoint.unit != unit) {
      u->fail("unit " + std::to_string(unit) +
              " contradicts the endpoint's unit=" + std::to_string(d.endpoint.unit));
    }
    d.endpoint.unit = unit;
  }
  if (const auto r = n.optional("retries"))
    d.options.transport.retries = static_cast<int>(r->as_int(0, 10));
  if (const auto t = n.optional("response_timeout_ms")) {
    d.options.transport.response_timeout = std::chrono::milliseconds(t->as_int(1, 60000));
  }
  if (const auto t = n.optional("poll_interval_ms")) {
    d.options.poll_interval = std::chrono::milliseconds(t->as_int(1, 60000));
  }
  if (const auto t = n.optional("backoff_ms")) {
    d.options.transport.backoff_initial = std::chrono::milliseconds(t->as_int(1, 600000));
  }
  if (const auto t = n.optional("backoff_max_ms")) {
    d.options.transport.backoff_max = std::chrono::milliseconds(t->as_int(1, 3600000));
  }
  return d;
}

AxisLimits load_axis(const YamlNode& n) {
  n.allow_only({"continuous", "min_deg", "max_deg", "max_rate_dps", "max_accel_dps2",
                "in_position_tolerance_deg", "settle_time_s"});
  AxisLimits l;
  if (const auto c = n.optional("continuous")) l.continuous = c->as_bool();
  if (l.continuous) {
    for (const char* k : {"min_deg", "max_deg"}) {
      if (n.has(k)) n[k].fail("a continuous axis has no angle range");
    }
  } else {
    l.min_rad = n["min_deg"].as_double(-360.0, 360.0) * deg;
    l.max_rad = n["max_deg"].as_double(-360.0, 360.0) * deg;
    if (!(l.min_rad < l.max_rad)) n["max_deg"].fail("max_deg must be above min_deg");
  }
  l.max_rate = n["max_rate_dps"].as_double(1e-6, 1000.0) * deg;
  l.max_accel = n["max_accel_dps2"].as_double(1e-6, 10000.0) * deg;
  // The in-position register holds 1e-4 deg counts up to 6.5535 deg
  // (docs/turntable-register-map.md).
  l.in_position_tolerance_rad = n["in_position_tolerance_deg"].as_double(1e-4, 6.5) * deg;
  l.settle_time = seconds(n["settle_time_s"].as_double(0.0, 3600.0));
  return l;
}

TurntableLimits load_turntable_limits(const YamlNode& n) {
  n.allow_only({"watchdog_s", "outer", "middle", "inner"});
  TurntableLimits t;
  if (const auto w = n.optional("watchdog_s")) t.watchdog = seconds(w->as_double(0.1, 65.0));
  const auto names = modbus::turntable_axes();
  for (std::size_t i = 0; i < axis_count; ++i)
    t.axes[i] = load_axis(n[names[i]]);
  return t;
}

ChamberLimits load_chamber_limits(const YamlNode& n) {
  n.allow_only({"min_set_point_c", "max_set_point_c", "max_ramp_c_per_min", "safe_set_point_c",
                "stable_band_c", "stable_time_s"});
  ChamberLimits c;
  c.min_set_point_c = n["min_set_point_c"].as_double(-100.0, 300.0);
  c.max_set_point_c = n["max_set_point_c"].as_double(-100.0, 300.0);
  if (!(c.min_set_point_c < c.max_set_point_c)) {
    n["max_set_point_c"].fail("max_set_point_c must be above min_set_point_c");
  }
  c.max_ramp_c_per_min = n["max_ramp_c_per_min"].as_double(0.01, 100.0);
  const YamlNode safe = n["safe_set_point_c"];
  c.safe_set_point_c = safe.as_double(c.min_set_point_c, c.max_set_point_c);
  c.stable_band_c = n["stable_band_c"].as_double(0.01, 20.0);
  c.stable_time = seconds(n["stable_time_s"].as_double(0.0, 86400.0));
  return c;
}

ImuConfig load_imu(const YamlNode& n, bool simulated) {
  n.allow_only({"serial", "rate_hz", "base_id", "extended", "fd", "link", "max_loss_fraction",
                "heading_accuracy_deg"});
  ImuConfig imu;
  if (const auto s = n.optional("serial")) {
    imu.serial = s->as_string();
    if (const auto fault = devices::serial_fault(imu.serial)) s->fail(*fault);
  }
  if (const auto r = n.optional("rate_hz")) imu.rate_hz = r->as_double(10.0, 2000.0);
  if (const auto e = n.optional("extended")) imu.framing.extended = e->as_bool();
  if (const auto id = n.optional("base_id")) {
    // The IMU uses base_id .. base_id + 4 (docs/can-protocol.md).
    const std::int64_t top = imu.framing.extended ? 0x1FFFFFFB : 0x7FB;
    imu.framing.base_id = static_cast<std::uint32_t>(id->as_int(0, top));
  }
  if (const auto fd = n.optional("fd")) imu.framing.fd = fd->as_bool();
  if (const auto l = n.optional("max_loss_fraction"))
    imu.max_loss_fraction = l->as_double(0.0, 1.0);
  if (const auto a = n.optional("heading_accuracy_deg")) {
    imu.heading_accuracy_deg = a->as_double(1e-4, 10.0);
  }
  if (const auto link = n.optional("link")) {
    if (simulated) link->fail("a simulated bench has no CAN link to name (remove `link`)");
    imu.link = link->as_string();
    if (!imu.link.starts_with("socketcan:") && !imu.link.starts_with("socketcand:")) {
      link->fail("'" + imu.link + "' is not socketcan:IFACE or socketcand:HOST:PORT:BUS");
    }
  } else if (!simulated) {
    n.fail("a bench without `simulation` needs imu.link");
  }
  return imu;
}

SimulationConfig load_simulation(const YamlNode& n) {
  n.allow_only({"seed", "unit_seed", "imu_thermal", "air_reading_offset_c"});
  SimulationConfig s;
  constexpr std::int64_t max_seed = std::int64_t{1} << 53;
  if (const auto seed = n.optional("seed")) {
    s.seed = static_cast<std::uint64_t>(seed->as_int(0, max_seed));
  }
  if (const auto unit = n.optional("unit_seed")) {
    s.unit_seed = static_cast<std::uint64_t>(unit->as_int(0, max_seed));
  }
  if (const auto thermal = n.optional("imu_thermal")) {
    thermal->allow_only({"inner_on_tau_s", "inner_off_tau_s", "self_heating_c",
                         "self_heating_tau_s", "case_tau_s"});
    // A day bounds every time constant: a longer one is no warm-up a campaign could see end.
    const auto tau = [&thermal](const char* key, std::optional<double>& into) {
      if (const auto v = thermal->optional(key)) into = v->as_double(1.0, 86400.0);
    };
    tau("inner_on_tau_s", s.inner_on_tau_s);
    tau("inner_off_tau_s", s.inner_off_tau_s);
    tau("self_heating_tau_s", s.self_heating_tau_s);
    tau("case_tau_s", s.case_tau_s);
    if (const auto v = thermal->optional("self_heating_c"))
      s.self_heating_c = v->as_double(0.0, 20.0);
  }
  if (const auto offset = n.optional("air_reading_offset_c")) {
    s.air_reading_offset_c = offset->as_double(-5.0, 5.0);
  }
  return s;
}

// `stored`: the profiles' texts by path, none read from the disk; null: read them from the disk.
BenchConfig parse(const std::filesystem::path& file, std::string text, const SourceMap* stored) {
  BenchConfig b;
  b.file = file.string();
  const std::string& own = b.sources[b.file] = std::move(text);
  const YamlNode root = parse_yaml(b.file, own);
  root.allow_only({"site", "devices", "limits", "imu", "simulation"});
  const std::filesystem::path dir = file.parent_path().empty() ? "." : file.parent_path();
  const YamlNode site = root["site"];
  site.allow_only({"latitude_deg", "height_m"});
  b.latitude_rad = site["latitude_deg"].as_double(-89.0, 89.0) * deg;
  if (const auto h = site.optional("height_m")) b.height_m = h->as_double(-500.0, 10000.0);

  const YamlNode devices = root["devices"];
  devices.allow_only({"turntable", "chamber", "power"});
  const std::optional<YamlNode> limits = root.optional("limits");
  if (limits) limits->allow_only({"turntable", "chamber"});
  if (const auto t = devices.optional("turntable")) {
    b.turntable = load_device(*t, "turntable", "turntable", dir, {}, b.sources, stored);
    if (!limits || !limits->has("turntable")) t->fail("a turntable needs limits.turntable");
    b.turntable_limits = load_turntable_limits((*limits)["turntable"]);
  }
  if (const auto c = devices.optional("chamber")) {
    b.chamber = load_device(*c, "chamber", "chamber", dir, {}, b.sources, stored);
    if (!limits || !limits->has("chamber")) c->fail("a chamber needs limits.chamber");
    b.chamber_limits = load_chamber_limits((*limits)["chamber"]);
  }
  if (const auto p = devices.optional("power")) {
    PowerConfig pc;
    pc.device = load_device(*p, "power", "power_switch", dir,
                            {"imu_output", "imu_feedback", "safe_state"}, b.sources, stored);
    const YamlNode out = (*p)["imu_output"];
    pc.imu_output = out.as_string();
    const modbus::Register* coil = pc.device.profile.find(pc.imu_output);
    if (coil == nullptr || coil->table != modbus::Table::coil) {
      out.fail("profile " + pc.device.profile.name + " has no coil '" + pc.imu_output + "'");
    }
    if (const auto f = p->optional("imu_feedback")) {
      pc.imu_feedback = f->as_string();
      const modbus::Register* in = pc.device.profile.find(pc.imu_feedback);
      if (in == nullptr || in->table != modbus::Table::discrete_input) {
        f->fail("profile " + pc.device.profile.name + " has no discrete input '" + pc.imu_feedback +
                "'");
      }
    }
    if (const auto s = p->optional("safe_state")) {
      const std::string v = s->as_string();
      if (v == "keep") {
        pc.safe_state = modbus::SafeState::keep;
      } else if (v == "off") {
        pc.safe_state = modbus::SafeState::off;
      } else if (v == "on") {
        pc.safe_state = modbus::SafeState::on;
      } else {
        s->fail("'" + v + "' is not keep, off or on");
      }
    }
    b.power = std::move(pc);
  }
  if (const auto sim = root.optional("simulation")) b.simulation = load_simulation(*sim);
  if (const auto imu = root.optional("imu")) b.imu = load_imu(*imu, b.simulation.has_value());
  return b;
}

}  // namespace

BenchConfig load_bench_config(const std::filesystem::path& file) {
  return parse_bench_config(file, read_text_file(file));
}

BenchConfig parse_bench_config(const std::filesystem::path& file, std::string text) {
  return parse(file, std::move(text), nullptr);
}

BenchConfig stored_bench_config(const std::filesystem::path& file, const SourceMap& texts) {
  const auto found = texts.find(file.string());
  if (found == texts.end()) {
    throw devices::InputError(file.string(), "", "no stored text of the bench config");
  }
  return parse(file, found->second, &texts);
}

}  // namespace devices::config
