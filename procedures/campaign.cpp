#include "procedures/campaign.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <map>
#include <set>
#include <string_view>
#include <system_error>
#include <utility>

#include <nlohmann/json.hpp>

#include "alignment/units.hpp"
#include "devices/config/yaml_node.hpp"
#include "devices/input_error.hpp"
#include "devices/limits.hpp"
#include "devices/text.hpp"
#include "devices/text_file.hpp"
#include "procedures/plan.hpp"
#include "procedures/store/coefficient_files.hpp"

// The file format is docs/campaigns.md; every fault names the file, line and key through
// YamlNode::fail().
namespace procedures {
namespace {

namespace fs = std::filesystem;
using devices::Axis;
using devices::config::YamlNode;

using alignment::deg;

// The longest single wait a step may ask for. The paper's longest is a 4 h cold soak; a week is
// beyond any plan, so a longer value is a slip of units (minutes written as seconds...).
constexpr double max_wait_s = 7.0 * 86400.0;

// An alignment window shorter than a minute leaves the Kalman filter nothing to converge on after
// the coarse part; one longer than an hour is no longer an initial alignment.
constexpr double min_align_s = 60.0;
constexpr double max_align_s = 3600.0;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// The value of `n` in its enumeration's name table (one spelling for the files, the store and
/// the reports).
template <NamedEnum Enum>
Enum enum_of(const YamlNode& n) {
  const std::string text = n.as_string();
  if (const std::optional<Enum> value = from_name<Enum>(text)) return *value;
  n.fail(n.shown(text) + " is not one of " + known_names<Enum>());
}

/// A campaign or step name: it keys the stored records, is typed on command lines and is part of
/// recording file names, so it is kept to characters that need no quoting and to a length that
/// leaves a file name far below the 255 bytes a file system allows.
std::string name_of(const YamlNode& n) {
  constexpr std::size_t max_length = 64;
  std::string name = n.as_string();
  const bool plain = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.';
  });
  // Quoted only once known to be printable ASCII: the message must be valid text itself.
  if (!plain) n.fail("not a name (1 to 64 letters, digits, '-', '_' and '.')");
  if (name.size() > max_length) {
    n.fail("a name of " + std::to_string(name.size()) + " characters, longer than " +
           std::to_string(max_length));
  }
  return name;
}

/// A duration [s]: finite, positive (or zero where `zero_ok`), at most max_wait_s.
double seconds_of(const YamlNode& n, bool zero_ok) {
  const double v = n.as_double();
  if (v < 0.0 || (v == 0.0 && !zero_ok)) {
    n.fail(fmt(v) + " s is not a " + (zero_ok ? "non-negative" : "positive") + " duration");
  }
  if (v > max_wait_s) n.fail(fmt(v) + " s is longer than " + fmt(max_wait_s) + " s (7 days)");
  return v;
}

/// The optional duration `key` of `map`, or `fallback`.
double seconds_or(const YamlNode& map, std::string_view key, double fallback,
                  bool zero_ok = false) {
  const auto n = map.optional(key);
  return n ? seconds_of(*n, zero_ok) : fallback;
}

/// The devices a step may need from the bench config.
enum class Device { chamber, turntable, power };

/// Refuses a step (reported at `at`) that needs a device the bench config does not have: it would
/// otherwise fail in the middle of the night instead of at submission.
void require(const YamlNode& at, const std::string& what, std::initializer_list<Device> devices,
             const BenchSetup& bench) {
  for (const Device d : devices) {
    const bool present = d == Device::chamber     ? bench.has_chamber
                         : d == Device::turntable ? bench.has_turntable
                                                  : bench.has_power;
    const char* name = d == Device::chamber     ? "chamber"
                       : d == Device::turntable ? "turntable"
                                                : "IMU power switch (devices.power)";
    if (!present) {
      at.fail(what + " needs the " + name + ", and the bench config " + bench.file + " has none");
    }
  }
}

/// `temp_c` checked against the chamber's set point range; a fault is reported at `at` (the value,
/// or the step whose default it is, with `context` saying so).
double checked_set_point(const YamlNode& at, double temp_c, const BenchSetup& bench,
                         const std::string& context) {
  try {
    devices::check_set_point(bench.chamber_limits, temp_c);
  } catch (const devices::LimitError& e) {
    at.fail(context + e.what());
  }
  return temp_c;
}

/// The optional set point `key` of `step` [deg C], or its checked `fallback`.
double set_point_or(const YamlNode& step, std::string_view key, double fallback,
                    const BenchSetup& bench) {
  if (const auto n = step.optional(key)) return checked_set_point(*n, n->as_double(), bench, "");
  return checked_set_point(step, fallback, bench, "default " + std::string(key) + ": ");
}

/// The optional list of set points `key` of `step` [deg C] (at least one), or `fallback`.
std::vector<double> set_points_or(const YamlNode& step, std::string_view key,
                                  std::vector<double> fallback, const BenchSetup& bench) {
  const auto list = step.optional(key);
  if (!list) {
    for (const double t : fallback)
      checked_set_point(step, t, bench, "default " + std::string(key) + ": ");
    return fallback;
  }
  std::vector<double> out;
  for (const YamlNode& item : list->items())
    out.push_back(checked_set_point(item, item.as_double(), bench, ""));
  if (out.empty()) list->fail("needs at least one set point");
  return out;
}

/// `angle_rad` checked against the axis' range (any finite angle on a continuous axis); a fault
/// is reported at `at`. The angle is kept as written: the driver wraps it when it sends it.
double checked_angle(const YamlNode& at, Axis axis, double angle_rad, const BenchSetup& bench) {
  try {
    devices::check_angle(bench.turntable_limits, axis, angle_rad);
  } catch (const devices::LimitError& e) {
    at.fail(e.what());
  }
  return angle_rad;
}

/// A `position` map (axes absent: 0), or level when `map` is absent; faults of a default are
/// reported at `owner`.
Position position_of(const std::optional<YamlNode>& map, const YamlNode& owner,
                     const BenchSetup& bench) {
  if (map) map->allow_only({"outer_deg", "middle_deg", "inner_deg"});
  const std::array<std::pair<const char*, double Position::*>, devices::axis_count> axes{{
      {"outer_deg", &Position::outer_rad},
      {"middle_deg", &Position::middle_rad},
      {"inner_deg", &Position::inner_rad},
  }};
  Position p;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const auto value = map ? map->optional(axes[i].first) : std::nullopt;
    const YamlNode& at = value ? *value : map ? *map : owner;
    p.*axes[i].second =
        checked_angle(at, static_cast<Axis>(i), value ? value->as_double() * deg : 0.0, bench);
  }
  return p;
}

/// A series' positions: exactly one of `position`, `positions` or `full_circle`.
std::vector<Position> positions_of(const YamlNode& step, const BenchSetup& bench) {
  const std::array<std::optional<YamlNode>, 3> given{
      step.optional("position"), step.optional("positions"), step.optional("full_circle")};
  const std::optional<YamlNode>* chosen = nullptr;
  for (const auto& n : given) {
    if (!n) continue;
    if (chosen != nullptr) n->fail("give only one of position, positions or full_circle");
    chosen = &n;
  }
  if (chosen == nullptr) step.fail("missing key: one of position, positions or full_circle");
  if (given[0]) return {position_of(given[0], step, bench)};
  std::vector<Position> out;
  if (given[1]) {
    const std::vector<YamlNode> items = given[1]->items();
    if (items.size() > max_series_positions) {
      given[1]->fail(std::to_string(items.size()) + " positions; a series has at most " +
                     std::to_string(max_series_positions));
    }
    for (const YamlNode& item : items)
      out.push_back(position_of(item, step, bench));
    if (out.empty()) given[1]->fail("needs at least one position");
    return out;
  }
  // full_circle: the outer (heading) axis at 0, step, ..., 360 - step deg, the others level.
  const YamlNode& circle = *given[2];
  circle.allow_only({"step_deg"});
  const YamlNode step_deg = circle["step_deg"];
  const double step_size = step_deg.as_double();
  // Checked before the circle is expanded: 1e-9 deg would be 3.6e11 positions.
  if (!(step_size >= min_full_circle_step_deg && step_size <= 180.0)) {
    step_deg.fail(fmt(step_size) + " deg is outside [" + fmt(min_full_circle_step_deg) +
                  ", 180] deg");
  }
  const double count_exact = 360.0 / step_size;
  const auto n = static_cast<std::size_t>(std::lround(count_exact));
  // Relative rounding of the division only; a step that does not divide 360 deg would leave the
  // circle unevenly sampled.
  if (std::fabs(count_exact - static_cast<double>(n)) > 1e-9 * count_exact) {
    step_deg.fail(fmt(step_size) + " deg does not divide 360 deg");
  }
  for (std::size_t i = 0; i < n; ++i) {
    Position p;
    p.outer_rad =
        checked_angle(circle, Axis::outer, static_cast<double>(i) * step_size * deg, bench);
    p.middle_rad = checked_angle(circle, Axis::middle, 0.0, bench);
    p.inner_rad = checked_angle(circle, Axis::inner, 0.0, bench);
    out.push_back(p);
  }
  return out;
}

/// The optional `align` map of `step`.
AlignSettings align_of(const YamlNode& step) {
  AlignSettings a;
  const auto n = step.optional("align");
  if (!n) return a;
  n->allow_only({"duration_s", "coarse_s"});
  const auto duration = n->optional("duration_s");
  if (duration) {
    a.duration_s = duration->as_double();
    if (a.duration_s < min_align_s || a.duration_s > max_align_s) {
      duration->fail(fmt(a.duration_s) + " s is outside " + fmt(min_align_s) + ".." +
                     fmt(max_align_s) + " s");
    }
  }
  const auto coarse = n->optional("coarse_s");
  if (coarse) a.coarse_s = coarse->as_double();
  if (!(a.coarse_s > 0.0 && a.coarse_s < a.duration_s)) {
    (coarse     ? *coarse
     : duration ? *duration
                : *n)
        .fail("coarse_s " + fmt(a.coarse_s) + " s must be positive and below duration_s " +
              fmt(a.duration_s) + " s (the fine alignment needs the rest)");
  }
  return a;
}

/// The optional `compensation` list of `step`: at least one set, none twice.
std::vector<CompensationSet> compensation_of(const YamlNode& step,
                                             std::vector<CompensationSet> fallback) {
  const auto n = step.optional("compensation");
  if (!n) return fallback;
  std::vector<CompensationSet> out;
  for (const YamlNode& item : n->items()) {
    const CompensationSet set = enum_of<CompensationSet>(item);
    if (std::find(out.begin(), out.end(), set) != out.end()) {
      item.fail(std::string("'") + to_string(set) + "' is listed twice");
    }
    out.push_back(set);
  }
  if (out.empty()) n->fail("needs at least one compensation set");
  return out;
}

/// Refuses `key` in `step`, with `why`.
void refuse(const YamlNode& step, std::string_view key, const std::string& why) {
  if (const auto n = step.optional(key)) n->fail(why);
}

Step soak_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "set_point_c", "imu_power", "wait_stable", "duration_s"});
  SoakStep s;
  s.name = name_of(n["name"]);
  const auto wait = n.optional("wait_stable");
  if (wait) s.wait_stable = wait->as_bool();
  if (s.wait_stable) {
    require(wait ? *wait : n["kind"], "waiting for a stable chamber (wait_stable, default true)",
            {Device::chamber}, bench);
  }
  if (const auto t = n.optional("set_point_c")) {
    require(*t, "a set point", {Device::chamber}, bench);
    s.set_point_c = checked_set_point(*t, t->as_double(), bench, "");
  }
  if (const auto p = n.optional("imu_power")) {
    require(*p, "switching the IMU", {Device::power}, bench);
    s.imu_power = p->as_bool();
  }
  // A soak of 0 s is a plain "set and wait until stable".
  s.duration_s = seconds_or(n, "duration_s", s.duration_s, true);
  return s;
}

Step align_step_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "position", "align", "compensation"});
  require(n["kind"], "an align step", {Device::turntable}, bench);
  AlignStep s;
  s.name = name_of(n["name"]);
  s.position = position_of(n.optional("position"), n, bench);
  s.align = align_of(n);
  s.compensation = compensation_of(n, s.compensation);
  return s;
}

Step series_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "table", "start", "position", "positions", "full_circle", "repeats",
                "align", "compensation", "ambient_c", "cold_soak_s", "preheat_s", "restart_off_s",
                "off_s"});
  require(n["kind"], "a series", {Device::chamber, Device::turntable, Device::power}, bench);
  SeriesStep s;
  s.name = name_of(n["name"]);
  s.table = s.name;
  if (const auto t = n.optional("table")) {
    s.table = t->as_string();
    if (const auto fault = devices::title_fault(s.table)) t->fail("the table's title " + *fault);
  }
  s.start = enum_of<Start>(n["start"]);
  s.positions = positions_of(n, bench);
  if (const auto r = n.optional("repeats"))
    s.repeats = static_cast<std::size_t>(r->as_int(1, 1000));
  s.align = align_of(n);
  s.compensation = compensation_of(n, s.compensation);
  s.ambient_c = set_point_or(n, "ambient_c", s.ambient_c, bench);
  // A key of the other start would be silently ignored, and its writer would believe it mattered.
  if (s.start == Start::cold) {
    refuse(n, "preheat_s", "a cold start has no preheat (the IMU is off until it aligns)");
    refuse(n, "restart_off_s", "a cold start has no restart (the IMU is off until it aligns)");
    refuse(n, "off_s", "a cold start is off for its whole soak (cold_soak_s)");
    s.cold_soak_s = seconds_or(n, "cold_soak_s", s.cold_soak_s);
  } else if (s.start == Start::warm) {
    refuse(n, "cold_soak_s", "a warm start has no unpowered soak");
    refuse(n, "off_s", "a warm start preheats after its restart (restart_off_s)");
    s.preheat_s = seconds_or(n, "preheat_s", s.preheat_s);
    s.restart_off_s = seconds_or(n, "restart_off_s", s.restart_off_s);
  } else {
    refuse(n, "cold_soak_s", "a restart has no unpowered soak (off_s is its time off)");
    refuse(n, "restart_off_s", "a restart's time off is off_s");
    s.preheat_s = seconds_or(n, "preheat_s", s.preheat_s);
    s.off_s = seconds_or(n, "off_s", s.off_s);
  }
  return s;
}

Step temperature_calibration_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "position", "ambient_c", "preheat_s", "profile_c", "dwell_s"});
  require(n["kind"], "a temperature calibration",
          {Device::chamber, Device::turntable, Device::power}, bench);
  TemperatureCalibrationStep s;
  s.name = name_of(n["name"]);
  s.position = position_of(n.optional("position"), n, bench);
  s.ambient_c = set_point_or(n, "ambient_c", s.ambient_c, bench);
  s.preheat_s = seconds_or(n, "preheat_s", s.preheat_s);
  s.profile_c = set_points_or(n, "profile_c", s.profile_c, bench);
  s.dwell_s = seconds_or(n, "dwell_s", s.dwell_s);
  return s;
}

Step slope_calibration_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "position", "temperatures_c", "starts_per_temperature",
                "cold_soak_s", "record_s", "restart_off_s", "restart_record_s"});
  require(n["kind"], "a slope calibration", {Device::chamber, Device::turntable, Device::power},
          bench);
  SlopeCalibrationStep s;
  s.name = name_of(n["name"]);
  s.position = position_of(n.optional("position"), n, bench);
  s.temperatures_c = set_points_or(n, "temperatures_c", s.temperatures_c, bench);
  if (const auto k = n.optional("starts_per_temperature")) {
    s.starts_per_temperature = static_cast<std::size_t>(k->as_int(1, 100));
  }
  s.cold_soak_s = seconds_or(n, "cold_soak_s", s.cold_soak_s);
  s.record_s = seconds_or(n, "record_s", s.record_s);
  if (const auto list = n.optional("restart_off_s")) {
    s.restart_off_s.clear();
    for (const YamlNode& item : list->items())
      s.restart_off_s.push_back(seconds_of(item, false));
    // The cold starts' soak is one off time; the fit needs another to find how the inner state
    // relaxes unpowered.
    if (s.restart_off_s.empty()) {
      list->fail(
          "needs at least one off time: eq. 16's unpowered time constant is found from "
          "restarts");
    }
  }
  s.restart_record_s = seconds_or(n, "restart_record_s", s.restart_record_s);
  return s;
}

Step multiposition_calibration_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "positions", "ambient_c", "preheat_s", "dwell_s"});
  require(n["kind"], "a multi-position calibration",
          {Device::chamber, Device::turntable, Device::power}, bench);
  MultipositionCalibrationStep s;
  s.name = name_of(n["name"]);
  if (const auto p = n.optional("positions")) {
    s.positions = static_cast<std::size_t>(p->as_int(1, 1000));
    if (s.positions != 6 && s.positions != 18 && s.positions != 24) {
      p->fail(std::to_string(s.positions) +
              " positions: the schemes are 6 (each axis up and down), 18 and 24; fewer than six "
              "cannot separate the twelve parameters");
    }
  }
  s.ambient_c = set_point_or(n, "ambient_c", s.ambient_c, bench);
  s.preheat_s = seconds_or(n, "preheat_s", s.preheat_s, true);
  const auto dwell = n.optional("dwell_s");
  s.dwell_s = seconds_or(n, "dwell_s", s.dwell_s);
  // A position's mean is judged against its nominal input (1e-3 g, 1 deg/h): a dwell of a few
  // samples leaves the noise to fail that at night. Ten seconds and a hundred samples average a
  // navigation-grade IMU's noise far below it (3 micro-g, 0.02 deg/h at 10 s).
  const double min_dwell_s =
      std::max(min_multiposition_dwell_s, min_multiposition_dwell_samples / bench.imu.rate_hz);
  if (!(s.dwell_s >= min_dwell_s)) {
    (dwell ? *dwell : n)
        .fail("dwell_s " + fmt(s.dwell_s) + " s is shorter than " + fmt(min_dwell_s) +
              " s: a position's mean needs at least " + fmt(min_multiposition_dwell_s) + " s and " +
              fmt(min_multiposition_dwell_samples) + " samples (the IMU's " +
              fmt(bench.imu.rate_hz) + " Hz)");
  }
  for (const Position& p : multiposition_scheme(s.positions)) {
    checked_angle(n["kind"], Axis::middle, p.middle_rad, bench);
    checked_angle(n["kind"], Axis::inner, p.inner_rad, bench);
  }
  return s;
}

Step rate_calibration_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "rate_dps", "revolutions", "ambient_c", "preheat_s"});
  require(n["kind"], "a rate calibration", {Device::chamber, Device::turntable, Device::power},
          bench);
  RateCalibrationStep s;
  s.name = name_of(n["name"]);
  if (const auto r = n.optional("rate_dps")) {
    s.rate_dps = r->as_double();
    const double max_dps = bench.turntable_limits.axes[0].max_rate / deg;
    // A run slower than 1 deg/s is mostly Earth rate and takes hours a turn.
    if (!(s.rate_dps >= 1.0 && s.rate_dps <= max_dps)) {
      r->fail(fmt(s.rate_dps) + " deg/s is outside 1.." + fmt(max_dps) +
              " deg/s (the outer axis' rate limit)");
    }
  }
  if (const auto k = n.optional("revolutions"))
    s.revolutions = static_cast<std::size_t>(k->as_int(1, 100));
  s.ambient_c = set_point_or(n, "ambient_c", s.ambient_c, bench);
  s.preheat_s = seconds_or(n, "preheat_s", s.preheat_s, true);
  for (const Position& p : rate_scheme()) {
    checked_angle(n["kind"], Axis::middle, p.middle_rad, bench);
    checked_angle(n["kind"], Axis::inner, p.inner_rad, bench);
  }
  return s;
}

Step static_record_of(const YamlNode& n, const BenchSetup& bench) {
  n.allow_only({"kind", "name", "position", "start", "ambient_c", "cold_soak_s", "preheat_s",
                "duration_s", "cluster_times_s", "warmup_band_ug", "averaging_s"});
  require(n["kind"], "a static record", {Device::chamber, Device::turntable, Device::power}, bench);
  StaticRecordStep s;
  s.name = name_of(n["name"]);
  s.position = position_of(n.optional("position"), n, bench);
  if (const auto start = n.optional("start")) {
    s.start = enum_of<Start>(*start);
    if (s.start == Start::restart) start->fail("a static record starts cold or warm");
  }
  s.ambient_c = set_point_or(n, "ambient_c", s.ambient_c, bench);
  if (s.start == Start::cold) {
    refuse(n, "preheat_s", "a cold record starts at power-on, without a preheat");
    s.cold_soak_s = seconds_or(n, "cold_soak_s", s.cold_soak_s);
  } else {
    refuse(n, "cold_soak_s", "a warm record has no unpowered soak");
    refuse(n, "warmup_band_ug", "the warm-up time is read from a cold record (start: cold)");
    s.preheat_s = seconds_or(n, "preheat_s", s.preheat_s, true);
  }
  s.duration_s = seconds_or(n, "duration_s", s.duration_s);
  if (const auto list = n.optional("cluster_times_s")) {
    for (const YamlNode& item : list->items()) {
      const double tau = seconds_of(item, false);
      // Nine clusters give the deviation a 25 % error (alignment/allan.hpp).
      if (tau * 9.0 > s.duration_s) {
        item.fail("a cluster time of " + fmt(tau) + " s needs a record of at least " +
                  fmt(9.0 * tau) + " s (nine clusters); duration_s is " + fmt(s.duration_s) + " s");
      }
      s.cluster_times_s.push_back(tau);
    }
  }
  if (const auto b = n.optional("warmup_band_ug")) {
    s.warmup_band_ug = b->as_double();
    if (!(s.warmup_band_ug > 0.0 && s.warmup_band_ug <= 10000.0))
      b->fail(fmt(s.warmup_band_ug) + " micro-g is outside (0, 10000]");
  }
  const auto averaging = n.optional("averaging_s");
  s.averaging_s = seconds_or(n, "averaging_s", s.averaging_s);
  if (s.averaging_s * 2.0 > s.duration_s) {
    (averaging ? *averaging : n)
        .fail("averaging_s " + fmt(s.averaging_s) + " s needs a record of at least two means: " +
              "duration_s is " + fmt(s.duration_s) + " s");
  }
  return s;
}

/// One `kind:` step.
Step step_of(const YamlNode& n, const BenchSetup& bench) {
  using Parse = Step (*)(const YamlNode&, const BenchSetup&);
  // The kind names are step_kind()'s, so the files and the records cannot spell them apart.
  const std::array<std::pair<Step, Parse>, std::variant_size_v<Step>> kinds{{
      {SoakStep{}, soak_of},
      {AlignStep{}, align_step_of},
      {SeriesStep{}, series_of},
      {TemperatureCalibrationStep{}, temperature_calibration_of},
      {SlopeCalibrationStep{}, slope_calibration_of},
      {MultipositionCalibrationStep{}, multiposition_calibration_of},
      {RateCalibrationStep{}, rate_calibration_of},
      {StaticRecordStep{}, static_record_of},
  }};
  const YamlNode kind = n["kind"];
  const std::string text = kind.as_string();
  std::string known;
  for (const auto& [prototype, parse] : kinds) {
    if (text == step_kind(prototype)) return parse(n, bench);
    known += std::string(step_kind(prototype)) + ", ";
  }
  kind.fail("unknown step kind " + kind.shown(text) + " (known: " + known +
            "or a step `include: FILE`)");
}

// The table angles (outer, middle, inner) [deg] of a position.
Position degrees_position(double outer, double middle, double inner) {
  return {outer * deg, middle * deg, inner * deg};
}

/// Reads campaign files: one per campaign, plus the files it includes and its calibrations.
class Reader {
 public:
  /// Checks steps against `bench`, or only follows the file references when it is null; reads
  /// from `given` alone when it is set, else from the disk.
  Reader(const BenchSetup* bench, const SourceTexts* given) : bench_(bench), given_(given) {}

  /// `file` as a campaign of its own, includes expanded and calibration files checked.
  Campaign campaign(const fs::path& file) {
    const YamlNode root = devices::config::parse_yaml(file.string(), text_of(file));
    // No pop on a throw: the first fault ends the whole load.
    chain_.push_back(file);
    Campaign c;
    c.file = file;
    header(root, dir_of(file), c);
    Names names;
    // A calibration file read from here is a campaign of its own, with its own count.
    const std::size_t outer_units = units_;
    units_ = 0;
    expand(root, dir_of(file), c.steps, names);
    units_ = outer_units;
    chain_.pop_back();
    return c;
  }

  /// Every file read so far, with its text.
  SourceTexts& files() noexcept { return read_; }

 private:
  /// Step name -> "FILE:LINE" where it was first used.
  using Names = std::map<std::string, std::string>;

  static fs::path dir_of(const fs::path& file) {
    return file.parent_path().empty() ? fs::path(".") : file.parent_path();
  }

  /// Whether `file` is there: among the given texts, or on the disk (where text_of() refuses
  /// what is not a regular file, saying what it is).
  bool exists(const fs::path& file) const {
    std::error_code ec;
    return given_ != nullptr ? given_->count(file.string()) != 0 : fs::exists(file, ec);
  }

  /// The text of `file`, read once and kept; the files of one campaign share one size limit.
  const std::string& text_of(const fs::path& file) {
    const std::string name = file.string();
    if (const auto known = read_.find(name); known != read_.end()) return known->second;
    std::string text;
    if (given_ != nullptr) {
      const auto sent = given_->find(name);
      if (sent == given_->end())
        throw devices::InputError(name, "", "was not sent with the campaign");
      text = sent->second;
      if (text.size() > devices::max_text_file_bytes) {
        throw devices::InputError(name, "",
                                  "is " + std::to_string(text.size()) +
                                      " bytes, over the limit of " +
                                      std::to_string(devices::max_text_file_bytes) + " bytes");
      }
    } else {
      text = devices::read_text_file(file);
    }
    total_ += text.size();
    if (total_ > max_campaign_bytes) {
      throw devices::InputError(name, "",
                                "takes the campaign's files over their limit of " +
                                    std::to_string(max_campaign_bytes) + " bytes together");
    }
    return read_.emplace(name, std::move(text)).first->second;
  }

  /// Everything but the steps. An included file goes through here too, so it must be a valid
  /// campaign of its own, although only its steps are used.
  void header(const YamlNode& root, const fs::path& dir, Campaign& c) {
    root.allow_only({"name", "description", "coefficients", "calibrations", "steps"});
    c.name = name_of(root["name"]);
    if (const auto d = root.optional("description")) c.description = d->as_string();
    if (const auto k = root.optional("coefficients")) {
      const fs::path file = (dir / k->as_string()).lexically_normal();
      if (!exists(file)) k->fail("no coefficients file " + file.string());
      // Read now: the run imports this text, not whatever the file holds by then.
      const std::string& text = text_of(file);
      // Checked as the run will import it (every set, file:line:key), and for the bench's IMU,
      // so that a bad file is refused at submission and by a dry run, not at the first step.
      if (bench_ != nullptr) {
        const std::vector<CoefficientSet> sets = import_coefficients(file, text);
        const std::string& serial = bench_->imu.serial;
        if (std::none_of(sets.begin(), sets.end(),
                         [&](const CoefficientSet& set) { return set.imu_serial == serial; })) {
          k->fail(file.string() + " holds no coefficients for IMU " + devices::printable(serial) +
                  ", the bench's");
        }
      }
      c.coefficients_file = file;
    }
    if (const auto cal = root.optional("calibrations")) {
      cal->allow_only({"temperature", "slope"});
      c.temperature_calibration = calibration<TemperatureCalibrationStep>(*cal, "temperature", dir);
      c.slope_calibration = calibration<SlopeCalibrationStep>(*cal, "slope", dir);
    }
  }

  /// The calibration campaign `key`, loaded now so that a fault in it is found before anything
  /// moves, and refused unless it has a step of kind `Calibration`.
  template <class Calibration>
  std::optional<fs::path> calibration(const YamlNode& calibrations, std::string_view key,
                                      const fs::path& dir) {
    const auto n = calibrations.optional(key);
    if (!n) return std::nullopt;
    const fs::path file = next_file(*n, dir, "calibration");
    // Loaded once per validation: campaigns whose calibrations share files (a DAG) would
    // otherwise be read once per path through it, 2^depth times.
    auto loaded = calibrations_.find(file.string());
    if (loaded == calibrations_.end()) {
      Campaign c = campaign(file);
      loaded = calibrations_.emplace(file.string(), std::move(c)).first;
    }
    const Campaign& c = loaded->second;
    const bool found = std::any_of(c.steps.begin(), c.steps.end(), [](const Step& s) {
      return std::holds_alternative<Calibration>(s);
    });
    if (!found && bench_ != nullptr) {
      n->fail(file.string() + " has no " + step_kind(Step(Calibration{})) + " step");
    }
    return file;
  }

  /// The campaign file named by `n`, relative to `dir`: it must exist and must not be one of the
  /// files being read (`what` names the kind of reference in the cycle's message).
  fs::path next_file(const YamlNode& n, const fs::path& dir, const std::string& what) const {
    fs::path file = (dir / n.as_string()).lexically_normal();
    if (!exists(file)) {
      n.fail("no campaign file " + file.string() +
             (given_ != nullptr ? " among the files sent with the campaign" : ""));
    }
    const auto open = std::find_if(chain_.begin(), chain_.end(), [&](const fs::path& f) {
      // Sent texts are named by normal paths only: the same file is the same name. On the disk
      // a symbolic link can give one file two names.
      if (given_ != nullptr) return f == file;
      std::error_code ec;
      return fs::equivalent(f, file, ec);
    });
    if (open != chain_.end()) {
      std::string cycle = what + " cycle: ";
      for (auto f = open; f != chain_.end(); ++f)
        cycle += f->string() + " -> ";
      n.fail(cycle + file.string());
    }
    // Each level is a recursion of the reader: bounded here, far below what its stack takes.
    if (chain_.size() >= max_campaign_depth) {
      n.fail(what + " of " + file.string() + " nested " + std::to_string(chain_.size() + 1) +
             " files deep; a campaign nests at most " + std::to_string(max_campaign_depth) +
             " files (includes and calibration campaigns)");
    }
    return file;
  }

  /// Appends the steps of `root` to `steps`, with `include:` steps replaced by the included
  /// file's steps; names must be unique across all of them.
  void expand(const YamlNode& root, const fs::path& dir, std::vector<Step>& steps, Names& names) {
    const YamlNode list = root["steps"];
    const std::vector<YamlNode> items = list.items();
    if (items.empty()) list.fail("needs at least one step");
    for (const YamlNode& item : items) {
      if (!item.is_map()) item.fail("expected a step: a map with `kind:`, or `include: FILE`");
      if (item.has("include")) {
        item.allow_only({"include"});
        const fs::path file = next_file(item["include"], dir, "include");
        // Only the files are wanted: one included twice has nothing new to give (and an include
        // DAG would be read once per path through it). With steps, a second include of a file
        // repeats its step names and is refused at the first.
        if (bench_ == nullptr && !expanded_.insert(file.string()).second) continue;
        const YamlNode included = devices::config::parse_yaml(file.string(), text_of(file));
        chain_.push_back(file);
        Campaign ignored;
        header(included, dir_of(file), ignored);
        expand(included, dir_of(file), steps, names);
        chain_.pop_back();
        continue;
      }
      if (bench_ == nullptr) continue;  // only the files are wanted
      Step step = step_of(item, *bench_);
      // Each step is bounded (repeats, positions), so the count cannot overflow.
      units_ += units_of(step);
      if (units_ > max_campaign_units) {
        item.fail("the campaign would have " + std::to_string(units_) +
                  " trials and calibration records with this step; at most " +
                  std::to_string(max_campaign_units) + " in one campaign");
      }
      const YamlNode name = item["name"];
      const auto [first, fresh] =
          names.try_emplace(step_name(step), name.file() + ":" + std::to_string(name.line()));
      if (!fresh) {
        name.fail("step name '" + step_name(step) + "' is used twice (first at " + first->second +
                  ")");
      }
      steps.push_back(std::move(step));
    }
  }

  const BenchSetup* bench_;
  const SourceTexts* given_;
  std::vector<fs::path> chain_;                   ///< the files being read, outermost first
  std::map<std::string, Campaign> calibrations_;  ///< calibration campaigns loaded, by file
  std::set<std::string> expanded_;  ///< included files expanded (only when no bench is checked)
  SourceTexts read_;
  std::size_t total_ = 0;  ///< bytes of read_
  std::size_t units_ = 0;  ///< trials and records of the campaign being read so far
};

}  // namespace

std::vector<Position> multiposition_scheme(std::size_t positions) {
  // Pitch (middle) and roll (inner) put each body axis up and down: level, upside down, pitch
  // +-90 (y up, down), roll -+90 (x up, down).
  std::vector<Position> six{degrees_position(0, 0, 0),   degrees_position(0, 0, 180),
                            degrees_position(0, 90, 0),  degrees_position(0, -90, 0),
                            degrees_position(0, 0, -90), degrees_position(0, 0, 90)};
  if (positions == 6) return six;
  std::vector<Position> out;
  if (positions == 24) {
    // The six at four headings: the same specific forces, the Earth rate turned.
    for (const double heading : {0.0, 90.0, 180.0, 270.0}) {
      for (const Position& p : six)
        out.push_back({heading * deg, p.middle_rad, p.inner_rad});
    }
    return out;
  }
  if (positions != 18) return {};
  out = six;
  // The twelve edges of the cube between them: the y-z, x-z and x-y diagonals.
  for (const double pitch : {45.0, -45.0}) {
    out.push_back(degrees_position(0, pitch, 0));
    out.push_back(degrees_position(0, pitch, 180));
    out.push_back(degrees_position(0, pitch, 90));
    out.push_back(degrees_position(0, pitch, -90));
  }
  for (const double roll : {45.0, -45.0, 135.0, -135.0})
    out.push_back(degrees_position(0, 0, roll));
  return out;
}

std::vector<Position> rate_scheme() {
  // z, y and x up; each run turns the outer (vertical) axis about the axis that is up.
  return {degrees_position(0, 0, 0), degrees_position(0, 90, 0), degrees_position(0, 0, -90)};
}

Campaign load_campaign(const std::filesystem::path& file, const BenchSetup& bench) {
  Reader reader(&bench, nullptr);
  Campaign c = reader.campaign(file);
  c.files = std::move(reader.files());
  return c;
}

Campaign load_campaign(const std::filesystem::path& file, const BenchSetup& bench,
                       const SourceTexts& texts) {
  Reader reader(&bench, &texts);
  Campaign c = reader.campaign(file);
  c.files = std::move(reader.files());
  return c;
}

SourceTexts read_campaign_files(const std::filesystem::path& file) {
  Reader reader(nullptr, nullptr);
  reader.campaign(file);
  return std::move(reader.files());
}

std::string texts_json(const SourceTexts& texts) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [path, text] : texts)
    j[path] = text;
  // Texts are checked as UTF-8 where they are read; a stray byte must not stop a run here.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::optional<SourceTexts> texts_from_json(const std::string& json) {
  const nlohmann::json j = nlohmann::json::parse(json, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  SourceTexts out;
  for (const auto& [path, text] : j.items()) {
    if (!text.is_string()) return std::nullopt;
    out.emplace(path, text.get<std::string>());
  }
  return out;
}

std::string stored_text(const Campaign& campaign, const BenchSetup& bench) {
  SourceTexts all = campaign.files;
  all.insert(bench.sources.begin(), bench.sources.end());
  return texts_json(all);
}

std::optional<std::string> changed_file(const std::string& stored, const std::string& current,
                                        const std::string& campaign_file) {
  const std::optional<SourceTexts> a = texts_from_json(stored);
  const std::optional<SourceTexts> b = texts_from_json(current);
  if (!a || !b) return campaign_file;
  auto i = a->begin();
  auto k = b->begin();
  // Both maps are in path order: the first path where they part is the changed file.
  for (; i != a->end() && k != b->end(); ++i, ++k) {
    if (i->first != k->first) return std::min(i->first, k->first);
    if (i->second != k->second) return i->first;
  }
  if (i != a->end()) return i->first;
  if (k != b->end()) return k->first;
  return std::nullopt;
}

}  // namespace procedures
