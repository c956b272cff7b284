#include "procedures/calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "alignment/attitude.hpp"
#include "alignment/earth.hpp"
#include "procedures/trial.hpp"

namespace procedures {
namespace {

// Feeds one record's samples into its bins: the error against the specific force the IMU must
// sense at rest at its attitude, less the `known` compensation, with the chamber air of the
// record's start as eq. 16's reference.
class RecordBins {
 public:
  RecordBins(Bench& bench, alignment::CalibrationArgument argument,
             const Eigen::Vector3d& specific_force_b, const alignment::ImuCompensation& known)
      : bins_(argument),
        specific_force_b_(specific_force_b),
        known_(known),
        interval_s_(1.0 / bench.config().imu.rate_hz),
        air_c_(bench.chamber_air_c()) {}

  Bench::SampleSink sink() {
    return [this](std::span<const alignment::ImuSample> samples) {
      if (!first_rise_c_ && !samples.empty()) first_rise_c_ = samples.front().temp_c - air_c_;
      if (bins_.add(samples, interval_s_, specific_force_b_, known_, air_c_) !=
          alignment::Status::ok) {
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
      p.argument_c = bin.argument_sum / n;
      for (Eigen::Index axis = 0; axis < 3; ++axis)
        p.bias[axis] = bin.error_sum(axis) / n;
      p.samples = bin.count;
      out.push_back(p);
    }
    return out;
  }

  std::size_t refused() const noexcept { return refused_; }
  /// The first sample's rise above the chamber air [deg C], once a sample came.
  std::optional<double> first_rise_c() const noexcept { return first_rise_c_; }

 private:
  alignment::BiasBins bins_;
  Eigen::Vector3d specific_force_b_;
  alignment::ImuCompensation known_;
  double interval_s_;
  double air_c_;  // the chamber air at the record's start: the chamber holds it
  std::size_t refused_ = 0;
  std::optional<double> first_rise_c_;
};

// The bins of an eq. 15 fit from its stored records.
alignment::BiasBins temperature_bins(const std::vector<CalibrationPoint>& points) {
  alignment::BiasBins bins(alignment::CalibrationArgument::temperature);
  for (const CalibrationPoint& p : points)
    bins.add_bin(to_bin(p));
  return bins;
}

// Commits a record's points, keeping them for the fit.
void commit(CalibrationRecords& records, const RecordBins& bins, std::size_t record) {
  std::vector<CalibrationPoint> points = bins.points(record);
  if (bins.refused() > 0) {
    throw std::runtime_error("calibration record " + std::to_string(record) + ": " +
                             std::to_string(bins.refused()) +
                             " batches of samples were not finite");
  }
  records.commit(record, points);
  records.done.insert(records.done.end(), points.begin(), points.end());
  records.committed = record + 1;
}

}  // namespace

alignment::BiasBins::Bin to_bin(const CalibrationPoint& point) {
  alignment::BiasBins::Bin b;
  b.count = point.samples;
  const auto n = static_cast<double>(point.samples);
  b.argument_sum = point.argument_c * n;
  b.error_sum = Eigen::Vector3d(point.bias[0], point.bias[1], point.bias[2]) * n;
  return b;
}

Eigen::Vector3d warm_level(const std::vector<CalibrationPoint>& points, std::size_t record) {
  double top = -std::numeric_limits<double>::infinity();
  for (const CalibrationPoint& p : points) {
    if (p.record == record && p.samples > 0) top = std::max(top, p.argument_c);
  }
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double n = 0.0;
  for (const CalibrationPoint& p : points) {
    if (p.record != record || p.argument_c < top - warm_level_band_c) continue;
    const auto w = static_cast<double>(p.samples);
    sum += Eigen::Vector3d(p.bias[0], p.bias[1], p.bias[2]) * w;
    n += w;
  }
  return n > 0.0 ? Eigen::Vector3d(sum / n) : Eigen::Vector3d::Zero();
}

alignment::BiasBins slope_bins(const std::vector<CalibrationPoint>& points,
                               std::optional<std::size_t> leave_out) {
  std::map<std::size_t, Eigen::Vector3d> levels;
  for (const CalibrationPoint& p : points) {
    if (p.record != leave_out && !levels.contains(p.record))
      levels[p.record] = warm_level(points, p.record);
  }
  alignment::BiasBins bins(alignment::CalibrationArgument::rise_above_air);
  for (const CalibrationPoint& p : points) {
    if (p.record == leave_out) continue;
    alignment::BiasBins::Bin b = to_bin(p);
    b.error_sum -= levels.at(p.record) * static_cast<double>(p.samples);
    bins.add_bin(b);
  }
  return bins;
}

std::size_t record_count(const TemperatureCalibrationStep& step) noexcept {
  return step.profile_c.size();
}

std::size_t record_count(const SlopeCalibrationStep& step) noexcept {
  return step.temperatures_c.size() * step.starts_per_temperature;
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
  for (std::size_t record = 0; record < record_count(step); ++record) {
    if (record < records.committed) continue;
    // A cold start at this record's chamber temperature: unpowered and soaked, then recorded
    // from power-on through the warm-up.
    bench.set_imu_power(false);
    bench.set_chamber(step.temperatures_c[record / step.starts_per_temperature], true);
    bench.move_to(step.position);
    bench.rest_turntable();
    bench.hold(step.cold_soak_s);
    bench.move_to(step.position);
    RecordBins bins(bench, alignment::CalibrationArgument::rise_above_air,
                    bench.rest_specific_force_b(), known);
    Recording rec(bench, records.recording(record), bins.sink());
    bench.set_imu_power(true);
    bench.collect(window_samples(step.record_s, bench.config().imu.rate_hz));
    rec.finish();
    // Eq. 16 is fitted against the rise above the air from a soaked start: an IMU not yet at
    // the air's temperature would put its case's lag into the fit. A soaked start is at the air
    // within the reading's noise and the chamber's band; a tenth of the self-heating the fit
    // spans is far outside those and far inside a short soak's error.
    if (const auto rise = bins.first_rise_c(); !rise || std::abs(*rise) > max_soaked_rise_c) {
      throw std::runtime_error(
          step.name + ": cold start " + std::to_string(record + 1) + " was " +
          (rise ? std::to_string(*rise) + " deg C from the chamber air" : "without samples") +
          " at power-on: not soaked (lengthen cold_soak_s)");
    }
    commit(records, bins, record);
  }
  CoefficientSet set = coefficient_set(slope_bins(records.done).fit(), CoefficientKind::slope,
                                       bench.config().imu.serial, step.name);
  // The set holds in the chamber air it was fitted in.
  const auto [lo, hi] = std::minmax_element(step.temperatures_c.begin(), step.temperatures_c.end());
  set.air_min_c = *lo;
  set.air_max_c = *hi;
  return set;
}

}  // namespace procedures
