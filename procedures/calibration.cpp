#include "procedures/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "alignment/attitude.hpp"
#include "alignment/earth.hpp"
#include "procedures/trial.hpp"

namespace procedures {
namespace {

// Feeds one record's samples into its bins: the error against the specific force the IMU must
// sense at rest at its attitude, less the `known` compensation.
class RecordBins {
 public:
  RecordBins(Bench& bench, alignment::CalibrationArgument argument,
             const Eigen::Vector3d& specific_force_b, const alignment::ImuCompensation& known,
             const alignment::CalibrationBinning& binning = {})
      : bins_(argument, binning),
        specific_force_b_(specific_force_b),
        known_(known),
        interval_s_(1.0 / bench.config().imu.rate_hz) {}

  Bench::SampleSink sink() {
    return [this](std::span<const alignment::ImuSample> samples) {
      if (bins_.add(samples, interval_s_, specific_force_b_, known_) != alignment::Status::ok) {
        ++refused_;
      }
    };
  }

  /// The bins as stored points of record `record`.
  std::vector<CalibrationPoint> points(std::size_t record) const {
    std::vector<CalibrationPoint> out;
    for (const auto& [key, bin] : bins_.bins()) {
      const auto n = static_cast<double>(bin.count);
      CalibrationPoint p;
      p.record = record;
      p.argument = bin.argument_sum / n;
      for (Eigen::Index axis = 0; axis < 3; ++axis)
        p.bias[axis] = bin.error_sum(axis) / n;
      p.samples = bin.count;
      out.push_back(p);
    }
    return out;
  }

  std::size_t refused() const noexcept { return refused_; }

 private:
  alignment::BiasBins bins_;
  Eigen::Vector3d specific_force_b_;
  alignment::ImuCompensation known_;
  double interval_s_;
  std::size_t refused_ = 0;
};

// The bins of an eq. 15 fit from its stored records.
alignment::BiasBins temperature_bins(const std::vector<CalibrationPoint>& points) {
  alignment::BiasBins bins(alignment::CalibrationArgument::temperature);
  for (const CalibrationPoint& p : points)
    bins.add_bin(to_bin(p));
  return bins;
}

// Commits a record's points and info, keeping them for the fit.
void commit(CalibrationRecords& records, const RecordBins& bins, std::size_t record,
            const CalibrationRecordInfo& info = {}) {
  std::vector<CalibrationPoint> points = bins.points(record);
  if (bins.refused() > 0) {
    throw std::runtime_error("calibration record " + std::to_string(record) + ": " +
                             std::to_string(bins.refused()) +
                             " batches of samples were not finite");
  }
  records.commit(record, points, info);
  records.done.insert(records.done.end(), points.begin(), points.end());
  records.info[record] = info;
  records.committed = record + 1;
}

}  // namespace

alignment::BiasBins::Bin to_bin(const CalibrationPoint& point) {
  alignment::BiasBins::Bin b;
  b.count = point.samples;
  const auto n = static_cast<double>(point.samples);
  b.argument_sum = point.argument * n;
  b.error_sum = Eigen::Vector3d(point.bias[0], point.bias[1], point.bias[2]) * n;
  return b;
}

std::vector<alignment::WarmupRecord> warmup_records(
    const std::vector<CalibrationPoint>& points,
    const std::map<std::size_t, CalibrationRecordInfo>& info, std::optional<std::size_t> leave_out,
    std::vector<std::size_t>* record_indices) {
  // A record's fullest bin: one with under half as many samples is a partial bin at its end.
  std::map<std::size_t, std::uint64_t> fullest;
  for (const CalibrationPoint& p : points)
    fullest[p.record] = std::max(fullest[p.record], p.samples);
  std::map<std::size_t, alignment::WarmupRecord> by_record;
  for (const CalibrationPoint& p : points) {
    if (p.record == leave_out || 2 * p.samples < fullest[p.record] || p.samples == 0) continue;
    const auto i = info.find(p.record);
    if (i == info.end()) continue;
    alignment::WarmupRecord& r = by_record[p.record];
    r.history = i->second.power_history;
    r.ambient_c = i->second.power_on_temp_c;
    r.bins.push_back({p.argument, Eigen::Vector3d(p.bias[0], p.bias[1], p.bias[2]),
                      static_cast<double>(p.samples)});
  }
  std::vector<alignment::WarmupRecord> out;
  for (auto& [record, r] : by_record) {
    out.push_back(std::move(r));
    if (record_indices != nullptr) record_indices->push_back(record);
  }
  return out;
}

namespace {

// The weighted least-squares slope of y against t over the bins up to `until_s`.
Eigen::Vector3d weighted_slope(const std::vector<alignment::WarmupBin>& bins,
                               const std::vector<Eigen::Vector3d>& y, double until_s) {
  double sw = 0.0;
  double st = 0.0;
  Eigen::Vector3d sy = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < bins.size(); ++i) {
    if (bins[i].t_s > until_s) continue;
    sw += bins[i].weight;
    st += bins[i].weight * bins[i].t_s;
    sy += bins[i].weight * y[i];
  }
  if (!(sw > 0.0)) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const double mt = st / sw;
  const Eigen::Vector3d my = sy / sw;
  double stt = 0.0;
  Eigen::Vector3d sty = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < bins.size(); ++i) {
    if (bins[i].t_s > until_s) continue;
    stt += bins[i].weight * (bins[i].t_s - mt) * (bins[i].t_s - mt);
    sty += bins[i].weight * (bins[i].t_s - mt) * (y[i] - my);
  }
  return stt > 0.0 ? Eigen::Vector3d(sty / stt)
                   : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace

std::vector<HeldOutRecord> leave_one_out(const std::vector<CalibrationPoint>& points,
                                         const std::map<std::size_t, CalibrationRecordInfo>& info,
                                         const alignment::WarmupCompensation& set,
                                         double window_s) {
  std::vector<std::size_t> indices;
  const std::vector<alignment::WarmupRecord> all =
      warmup_records(points, info, std::nullopt, &indices);
  std::vector<HeldOutRecord> out;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const alignment::WarmupRecord& r = all[i];
    HeldOutRecord h;
    h.record = indices[i];
    h.ambient_c = r.ambient_c;
    h.warmup_left = alignment::warmup_left(r.history, set.thermal).mid();
    h.cold = h.warmup_left >= cold_start_left;
    h.off_s = !r.history.intervals_s.empty() && r.history.intervals_s.back() < 0.0
                  ? -r.history.intervals_s.back()
                  : std::numeric_limits<double>::quiet_NaN();
    std::vector<Eigen::Vector3d> raw;
    for (const alignment::WarmupBin& b : r.bins)
      raw.push_back(b.error);
    h.raw_ramp = weighted_slope(r.bins, raw, window_s) * window_s;
    std::vector<alignment::WarmupRecord> others = all;
    others.erase(others.begin() + static_cast<std::ptrdiff_t>(i));
    const alignment::WarmupFit fit = alignment::fit_warmup(others, set.thermal);
    if (fit.status == alignment::Status::ok) {
      h.residual_ramp =
          weighted_slope(r.bins, alignment::warmup_residuals(fit.set, r, Eigen::Vector3d::Zero()),
                         window_s) *
          window_s;
      h.fitted = true;
    }
    out.push_back(h);
  }
  return out;
}

std::size_t record_count(const TemperatureCalibrationStep& step) noexcept {
  return step.profile_c.size();
}

std::size_t record_count(const SlopeCalibrationStep& step) noexcept {
  return step.temperatures_c.size() * (step.starts_per_temperature + step.restart_off_s.size());
}

std::string step_source(const std::string& step_name) {
  return "step " + step_name;
}

CoefficientSet coefficient_set(const alignment::AxisFits& fits, CoefficientKind kind,
                               const std::string& imu_serial, const std::string& step_name) {
  CoefficientSet set;
  set.imu_serial = imu_serial;
  set.kind = kind;
  set.source = step_source(step_name);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    if (fits.axes[axis].status != alignment::Status::ok) {
      throw std::runtime_error(
          step_name + ": the " + std::string(1, static_cast<char>('x' + axis)) +
          " axis fit failed: " + std::string(alignment::describe(fits.axes[axis].status)));
    }
    set.axes.push_back({axis, fits.axes[axis].cubic, {}});
  }
  return set;
}

CoefficientSet calibrate_temperature(Bench& bench, const TemperatureCalibrationStep& step,
                                     const std::optional<alignment::SensorModel>& accel_triad,
                                     CalibrationRecords& records) {
  alignment::ImuCompensation triad;
  triad.accel_triad = accel_triad;
  bool prepared = false;
  for (std::size_t record = 0; record < record_count(step); ++record) {
    if (record < records.committed) continue;
    if (!prepared) {
      // Level, powered and warm, at the set point this record ramps from: the start of the
      // profile, or where an interrupted profile stopped.
      bench.move_to(step.position);
      bench.set_sink({});
      bench.set_imu_power(true);
      bench.set_chamber(record == 0 ? step.ambient_c : step.profile_c[record - 1], true);
      bench.hold(step.preheat_s);
      prepared = true;
    }
    RecordBins bins(bench, alignment::CalibrationArgument::temperature,
                    bench.rest_specific_force_b(), triad);
    Recording rec(bench, records.recording(record), bins.sink());
    bench.set_chamber(step.profile_c[record], true);
    bench.hold(step.dwell_s);
    rec.finish();
    commit(records, bins, record);
  }
  const alignment::BiasBins all = temperature_bins(records.done);
  return coefficient_set(all.fit(), CoefficientKind::temperature, bench.config().imu.serial,
                         step.name);
}

CoefficientSet calibrate_slope(Bench& bench, const SlopeCalibrationStep& step,
                               const alignment::ImuCompensation& temperature,
                               CalibrationRecords& records) {
  alignment::ImuCompensation known;
  known.accel_triad = temperature.accel_triad;
  known.temperature = temperature.temperature;
  const std::size_t per_temperature = step.starts_per_temperature + step.restart_off_s.size();
  const double rate_hz = bench.config().imu.rate_hz;
  for (std::size_t record = 0; record < record_count(step); ++record) {
    if (record < records.committed) continue;
    const double chamber_c = step.temperatures_c[record / per_temperature];
    const std::size_t at = record % per_temperature;
    const bool cold = at < step.starts_per_temperature;
    if (cold) {
      // A cold start at this record's chamber temperature: unpowered and soaked, then recorded
      // from power-on through the warm-up.
      bench.set_imu_power(false);
      bench.set_chamber(chamber_c, true);
      bench.move_to(step.position);
      bench.rest_turntable();
      bench.hold(step.cold_soak_s);
      bench.move_to(step.position);
    } else {
      // A restart: the IMU has been on since the record before (or, in a resumed step, is
      // warmed for a cold start's record first), then is off for this record's off time.
      bench.set_chamber(chamber_c, true);
      bench.move_to(step.position);
      if (!bench.imu_powered()) {
        bench.set_imu_power(true);
        bench.hold(step.record_s);
      }
      bench.set_imu_power(false);
      bench.hold(step.restart_off_s[at - step.starts_per_temperature]);
    }
    RecordBins bins(bench, alignment::CalibrationArgument::time_since_power_on,
                    bench.rest_specific_force_b(), known, {slope_bin_s, 200});
    Recording rec(bench, records.recording(record), bins.sink());
    bench.set_imu_power(true);
    bench.collect(window_samples(cold ? step.record_s : step.restart_record_s, rate_hz));
    rec.finish();
    commit(records, bins, record, {bench.power_history(), bench.power_on_temp_c()});
  }
  const std::vector<alignment::WarmupRecord> data = warmup_records(records.done, records.info);
  const alignment::WarmupFit fit = alignment::fit_warmup(data);
  if (fit.status != alignment::Status::ok) {
    throw std::runtime_error(
        step.name + ": eq. 16 fit failed: " + std::string(alignment::describe(fit.status)) +
        (fit.status == alignment::Status::ill_conditioned
             ? " (the records do not pin the inner state's time constants)"
             : ""));
  }
  // A cold start is worth its place in the fit only if its soak left its state known.
  for (const auto& [index, info] : records.info) {
    const alignment::WarmupLeft left = alignment::warmup_left(info.power_history, fit.set.thermal);
    if (index % per_temperature < step.starts_per_temperature &&
        left.hi - left.lo > max_cold_start_uncertainty) {
      throw std::runtime_error(step.name + ": cold start " + std::to_string(index + 1) +
                               " may have kept " + std::to_string(100.0 * (1.0 - left.lo)) +
                               " % of its warmth: its soak is short against the unpowered time "
                               "constant of " +
                               std::to_string(fit.set.thermal.off_tau_s) +
                               " s (lengthen cold_soak_s)");
    }
  }
  return slope_coefficient_set(fit.set, bench.config().imu.serial, step_source(step.name));
}

}  // namespace procedures
