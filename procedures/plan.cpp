#include "procedures/plan.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <type_traits>

#include "alignment/attitude.hpp"
#include "alignment/units.hpp"
#include "devices/input_error.hpp"
#include "procedures/calibration.hpp"
#include "procedures/characterisation.hpp"

namespace procedures {
namespace {

namespace fs = std::filesystem;

// One decimal: angles and temperatures in a plan.
std::string one_decimal(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string position_text(const Position& p) {
  return "outer " + one_decimal(p.outer_rad / alignment::deg) + ", middle " +
         one_decimal(p.middle_rad / alignment::deg) + ", inner " +
         one_decimal(p.inner_rad / alignment::deg) + " deg";
}

// The bench's state as the estimate walks through the steps.
class Estimator {
 public:
  explicit Estimator(const BenchSetup& bench)
      : bench_(bench), chamber_c_(bench.chamber_limits.safe_set_point_c) {}

  const BenchSetup& bench() const noexcept { return bench_; }

  // Time for the chamber to ramp at the bench's ramp limit and be stable there.
  double chamber(double set_point_c) {
    if (!bench_.has_chamber) return 0.0;
    const devices::ChamberLimits& l = bench_.chamber_limits;
    const double ramp = std::abs(set_point_c - chamber_c_) / (l.max_ramp_c_per_min / 60.0);
    chamber_c_ = set_point_c;
    return ramp + std::chrono::duration<double>(l.stable_time).count();
  }

  // Time for the slowest axis to get there at its rate and acceleration limits, and settle.
  double move(const Position& to) {
    if (!bench_.has_turntable) return 0.0;
    const std::array<double, 3> from{at_.outer_rad, at_.middle_rad, at_.inner_rad};
    const std::array<double, 3> target{to.outer_rad, to.middle_rad, to.inner_rad};
    double slowest = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
      const devices::AxisLimits& a = bench_.turntable_limits.axes[i];
      double d = std::abs(target[i] - from[i]);
      if (a.continuous) d = std::abs(alignment::wrap_pi(target[i] - from[i]));
      const double t = d / a.max_rate + a.max_rate / a.max_accel +
                       std::chrono::duration<double>(a.settle_time).count();
      slowest = std::max(slowest, d > 0.0 ? t : 0.0);
    }
    at_ = to;
    return slowest;
  }

 private:
  const BenchSetup& bench_;
  double chamber_c_;
  Position at_;
};

PlannedStep plan_step(const SoakStep& s, Estimator& e) {
  PlannedStep p;
  if (s.set_point_c) p.estimated_s += s.wait_stable ? e.chamber(*s.set_point_c) : 0.0;
  p.estimated_s += s.duration_s;
  std::string line = "soak";
  if (s.set_point_c) line += " at " + one_decimal(*s.set_point_c) + " C";
  if (s.imu_power) line += *s.imu_power ? ", IMU on" : ", IMU off";
  p.details.push_back(line + " for " + format_duration(s.duration_s));
  return p;
}

PlannedStep plan_step(const AlignStep& s, Estimator& e) {
  PlannedStep p;
  p.estimated_s = e.move(s.position) + s.align.duration_s;
  p.details.push_back("align at " + position_text(s.position) + " for " +
                      format_duration(s.align.duration_s));
  return p;
}

PlannedStep plan_step(const SeriesStep& s, Estimator& e) {
  PlannedStep p;
  p.estimated_s = e.chamber(s.ambient_c);
  for (std::size_t i = 0; i < s.positions.size() * s.repeats; ++i) {
    const Position& at = s.positions[i / s.repeats];
    double t = e.move(at) + s.align.duration_s;
    std::string line = "trial " + std::to_string(i + 1) + ": " + to_string(s.start) + " at " +
                       position_text(at) + ": ";
    if (s.start == Start::cold) {
      t += s.cold_soak_s;
      line += "unpowered soak " + format_duration(s.cold_soak_s);
    } else if (s.start == Start::warm) {
      t += s.restart_off_s + s.preheat_s;
      line += "restart, preheat " + format_duration(s.preheat_s);
    } else {
      t += s.preheat_s + s.off_s;
      line += "preheat " + format_duration(s.preheat_s) + ", off " + format_duration(s.off_s);
    }
    p.estimated_s += t;
    p.details.push_back(line + ", align " + format_duration(s.align.duration_s));
  }
  return p;
}

PlannedStep plan_step(const TemperatureCalibrationStep& s, Estimator& e) {
  PlannedStep p;
  p.estimated_s = e.move(s.position) + e.chamber(s.ambient_c) + s.preheat_s;
  p.details.push_back("preheat " + format_duration(s.preheat_s) + " at " +
                      one_decimal(s.ambient_c) + " C");
  for (std::size_t i = 0; i < s.profile_c.size(); ++i) {
    p.estimated_s += e.chamber(s.profile_c[i]) + s.dwell_s;
    p.details.push_back("record " + std::to_string(i + 1) + ": ramp to " +
                        one_decimal(s.profile_c[i]) + " C, dwell " + format_duration(s.dwell_s));
  }
  return p;
}

PlannedStep plan_step(const SlopeCalibrationStep& s, Estimator& e) {
  PlannedStep p;
  p.estimated_s = e.move(s.position);
  const std::size_t per_temperature = s.starts_per_temperature + s.restart_off_s.size();
  for (std::size_t i = 0; i < record_count(s); ++i) {
    const double t_c = s.temperatures_c[i / per_temperature];
    const std::size_t at = i % per_temperature;
    const std::string record = "record " + std::to_string(i + 1) + ": ";
    if (at < s.starts_per_temperature) {
      p.estimated_s += (at == 0 ? e.chamber(t_c) : 0.0) + s.cold_soak_s + s.record_s;
      p.details.push_back(record + "cold start at " + one_decimal(t_c) + " C: unpowered soak " +
                          format_duration(s.cold_soak_s) + ", record " +
                          format_duration(s.record_s));
    } else {
      const double off = s.restart_off_s[at - s.starts_per_temperature];
      p.estimated_s += off + s.restart_record_s;
      p.details.push_back(record + "restart at " + one_decimal(t_c) + " C: off " +
                          format_duration(off) + ", record " + format_duration(s.restart_record_s));
    }
  }
  return p;
}

PlannedStep plan_step(const MultipositionCalibrationStep& s, Estimator& e) {
  PlannedStep p;
  const std::vector<Position> scheme = multiposition_scheme(s.positions);
  p.estimated_s = e.chamber(s.ambient_c) + s.preheat_s;
  p.details.push_back("preheat " + format_duration(s.preheat_s) + " at " +
                      one_decimal(s.ambient_c) + " C");
  for (std::size_t i = 0; i < scheme.size(); ++i) {
    p.estimated_s += e.move(scheme[i]) + s.dwell_s;
    p.details.push_back("record " + std::to_string(i + 1) + ": at " + position_text(scheme[i]) +
                        ", dwell " + format_duration(s.dwell_s));
  }
  return p;
}

PlannedStep plan_step(const RateCalibrationStep& s, Estimator& e) {
  const BenchSetup& bench = e.bench();
  PlannedStep p;
  p.estimated_s = e.chamber(s.ambient_c) + s.preheat_s;
  p.details.push_back("preheat " + format_duration(s.preheat_s) + " at " +
                      one_decimal(s.ambient_c) + " C");
  const double rate = s.rate_dps * alignment::deg;
  const double turns_s = static_cast<double>(s.revolutions) * 360.0 / s.rate_dps;
  const double ramp_s =
      bench.has_turntable ? 2.0 * rate / bench.turntable_limits.axes[0].max_accel + 1.0 : 0.0;
  for (std::size_t run = 0; run < record_count(s); ++run) {
    const Position at = rate_run_position(run);
    p.estimated_s += e.move(at) + turns_s + ramp_s;
    p.details.push_back("record " + std::to_string(run + 1) + ": at " + position_text(at) +
                        ", outer axis at " + one_decimal(rate_run_sign(run) * s.rate_dps) +
                        " deg/s for " + std::to_string(s.revolutions) + " turns (" +
                        format_duration(turns_s) + ")");
  }
  return p;
}

PlannedStep plan_step(const StaticRecordStep& s, Estimator& e) {
  PlannedStep p;
  p.estimated_s = e.chamber(s.ambient_c) + e.move(s.position) + s.duration_s +
                  (s.start == Start::cold ? s.cold_soak_s : s.preheat_s);
  p.details.push_back(std::string("record 1: ") + to_string(s.start) + " at " +
                      position_text(s.position) + ": " +
                      (s.start == Start::cold ? "unpowered soak " + format_duration(s.cold_soak_s)
                                              : "preheat " + format_duration(s.preheat_s)) +
                      ", record " + format_duration(s.duration_s));
  return p;
}

}  // namespace

std::size_t units_of(const Step& step) noexcept {
  return std::visit(
      [](const auto& s) -> std::size_t {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, SeriesStep>) {
          return s.positions.size() * s.repeats;
        } else if constexpr (std::is_same_v<T, AlignStep>) {
          return 1;
        } else if constexpr (std::is_same_v<T, SoakStep>) {
          return 0;
        } else {
          return record_count(s);
        }
      },
      step);
}

std::vector<CoefficientKind> needs(const Step& step) {
  std::vector<CompensationSet> sets;
  if (const auto* s = std::get_if<SeriesStep>(&step)) sets = s->compensation;
  if (const auto* a = std::get_if<AlignStep>(&step)) sets = a->compensation;
  if (std::holds_alternative<SlopeCalibrationStep>(step)) return {CoefficientKind::temperature};
  std::vector<CoefficientKind> kinds;
  for (const CompensationSet set : sets) {
    if (set != CompensationSet::none) kinds.push_back(CoefficientKind::temperature);
    if (set == CompensationSet::temperature_slope) kinds.push_back(CoefficientKind::slope);
  }
  std::sort(kinds.begin(), kinds.end());
  kinds.erase(std::unique(kinds.begin(), kinds.end()), kinds.end());
  return kinds;
}

std::vector<CoefficientKind> makes(const Step& step) {
  if (std::holds_alternative<TemperatureCalibrationStep>(step)) {
    return {CoefficientKind::temperature};
  }
  if (std::holds_alternative<SlopeCalibrationStep>(step)) return {CoefficientKind::slope};
  if (std::holds_alternative<MultipositionCalibrationStep>(step)) {
    return {CoefficientKind::accelerometer_triad};
  }
  if (std::holds_alternative<RateCalibrationStep>(step)) return {CoefficientKind::gyro_triad};
  return {};
}

Campaign with_calibrations(const Campaign& campaign, const BenchSetup& bench,
                           const std::function<bool(CoefficientKind)>& available) {
  std::set<CoefficientKind> have;
  for (const CoefficientKind k : {CoefficientKind::temperature, CoefficientKind::slope}) {
    if (available(k)) have.insert(k);
  }
  std::vector<Step> first;
  // Provides `kind` by the campaign's calibration file for it, after what that file needs.
  std::function<void(CoefficientKind, const std::string&)> provide =
      [&](CoefficientKind kind, const std::string& needed_by) {
        const std::optional<fs::path>& file = kind == CoefficientKind::temperature
                                                  ? campaign.temperature_calibration
                                                  : campaign.slope_calibration;
        if (!file) {
          throw devices::InputError(
              campaign.file.string(), "step " + needed_by,
              std::string("needs ") + to_string(kind) + " coefficients for IMU " +
                  bench.imu.serial +
                  ": the store has none, no earlier step makes them, and the campaign names "
                  "neither `coefficients` nor `calibrations." +
                  to_string(kind) + "`");
        }
        // From the texts read with the campaign: what was validated is what runs.
        const Campaign calibration = load_campaign(*file, bench, campaign.files);
        for (const Step& s : calibration.steps) {
          for (const CoefficientKind k : needs(s)) {
            if (have.count(k) == 0) provide(k, step_name(s));
          }
          first.push_back(s);
          for (const CoefficientKind k : makes(s))
            have.insert(k);
        }
      };
  for (const Step& s : campaign.steps) {
    for (const CoefficientKind k : needs(s)) {
      if (have.count(k) == 0) provide(k, step_name(s));
    }
    for (const CoefficientKind k : makes(s))
      have.insert(k);
  }
  if (first.empty()) return campaign;
  Campaign out = campaign;
  out.steps = std::move(first);
  out.steps.insert(out.steps.end(), campaign.steps.begin(), campaign.steps.end());
  return out;
}

Plan make_plan(const Campaign& campaign, const BenchSetup& bench) {
  Plan plan;
  Estimator e(bench);
  for (std::size_t i = 0; i < campaign.steps.size(); ++i) {
    const Step& step = campaign.steps[i];
    PlannedStep p = std::visit([&e](const auto& s) { return plan_step(s, e); }, step);
    p.index = i;
    p.name = step_name(step);
    p.kind = step_kind(step);
    p.units = units_of(step);
    plan.units += p.units;
    plan.estimated_s += p.estimated_s;
    plan.steps.push_back(std::move(p));
  }
  return plan;
}

std::string format_plan(const Plan& plan) {
  std::ostringstream out;
  for (const PlannedStep& s : plan.steps) {
    out << "step " << s.index + 1 << " of " << plan.steps.size() << ": " << s.name << " (" << s.kind
        << "), about " << format_duration(s.estimated_s) << "\n";
    for (const std::string& line : s.details)
      out << "    " << line << "\n";
  }
  out << "total: " << plan.units << " trials and records, about "
      << format_duration(plan.estimated_s) << " on the bench\n";
  return out.str();
}

std::string format_duration(double seconds) {
  const auto total = static_cast<long long>(std::llround(std::max(0.0, seconds)));
  const long long h = total / 3600;
  const long long m = (total % 3600) / 60;
  const long long s = total % 60;
  if (h > 0) return std::to_string(h) + " h " + std::to_string(m) + " min";
  if (m > 0) return std::to_string(m) + " min " + std::to_string(s) + " s";
  return std::to_string(s) + " s";
}

}  // namespace procedures
