#include "procedures/characterisation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "alignment/attitude.hpp"
#include "alignment/units.hpp"
#include "procedures/trial.hpp"

namespace procedures {
namespace {

// Refuses record `record` of `step`, saying why.
[[noreturn]] void refuse(const std::string& step, std::size_t record, const std::string& why) {
  throw std::runtime_error(step + ": record " + std::to_string(record + 1) + ": " + why);
}

// Refuses the record when `fault` (input_fault()) says its input was not the nominal one.
void refuse_if(const std::string& fault, std::size_t record, const std::string& step) {
  if (!fault.empty()) refuse(step, record, fault);
}

// The means of the first `count` samples of a record (the bench delivers whole batches, so a
// record ends a little after them): the specific force and the angular rate (each summed
// increment over the record's time) and the sensor temperature. A gap in the samples' times is
// counted as lost samples.
class RecordMeans {
 public:
  RecordMeans(double interval_s, std::size_t count) : interval_s_(interval_s), limit_(count) {}

  Bench::SampleSink sink() {
    return [this](std::span<const alignment::ImuSample> samples) {
      for (const alignment::ImuSample& s : samples) {
        if (count_ + refused_ >= limit_) return;
        if (last_t_s_ && std::abs(s.t_s - *last_t_s_ - interval_s_) > 0.5 * interval_s_) {
          lost_ += static_cast<std::size_t>(
              std::max(0.0, std::round((s.t_s - *last_t_s_) / interval_s_) - 1.0));
        }
        last_t_s_ = s.t_s;
        if (!s.dv.allFinite() || !s.dtheta.allFinite() || !std::isfinite(s.temp_c)) {
          ++refused_;
          continue;
        }
        dv_ += s.dv;
        dtheta_ += s.dtheta;
        temp_sum_ += s.temp_c;
        ++count_;
      }
    };
  }

  // The stored point of record `record`: `error` is the mean output less `truth`.
  CalibrationPoint point(std::size_t record, const Eigen::Vector3d& mean_output,
                         const Eigen::Vector3d& truth, const std::string& step) const {
    // A mean over a record with holes is not the mean over its turns or its dwell: refused,
    // never stored as a number.
    if (count_ < limit_) {
      refuse(step, record, std::to_string(count_) + " samples of " + std::to_string(limit_));
    }
    if (refused_ > 0) refuse(step, record, std::to_string(refused_) + " samples not finite");
    if (lost_ > 0) refuse(step, record, std::to_string(lost_) + " samples lost");
    CalibrationPoint p;
    p.record = record;
    p.argument = temp_sum_ / static_cast<double>(count_);
    for (Eigen::Index axis = 0; axis < 3; ++axis)
      p.bias[axis] = mean_output(axis) - truth(axis);
    p.samples = count_;
    return p;
  }

  Eigen::Vector3d specific_force() const { return dv_ / seconds(); }
  Eigen::Vector3d rate() const { return dtheta_ / seconds(); }

 private:
  double seconds() const { return static_cast<double>(count_) * interval_s_; }

  double interval_s_;
  std::size_t limit_;
  std::optional<double> last_t_s_;
  std::size_t lost_ = 0;
  Eigen::Vector3d dv_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dtheta_ = Eigen::Vector3d::Zero();
  double temp_sum_ = 0.0;
  std::uint64_t count_ = 0;
  std::size_t refused_ = 0;
};

Eigen::Matrix3d c_bn_of(const Position& p) {
  return alignment::dcm_from_euler({p.outer_rad, p.middle_rad, p.inner_rad});
}

// Commits a record's point, keeping it for the fit.
void commit(CalibrationRecords& records, const CalibrationPoint& point) {
  records.commit(point.record, {point}, {});
  records.done.push_back(point);
  records.committed = point.record + 1;
}

// The observation of one record: its nominal truth and its stored error. The a-priori sigma is
// a unit (the sigmas are scaled by the residuals, triad_set()).
alignment::SensorObservation observation(const Eigen::Vector3d& truth, const CalibrationPoint& p) {
  alignment::SensorObservation o;
  o.truth = truth;
  o.measured = truth + Eigen::Vector3d(p.bias[0], p.bias[1], p.bias[2]);
  o.sigma = 1.0;
  return o;
}

}  // namespace

std::string input_fault(const Eigen::Vector3d& measured, const Eigen::Vector3d& nominal,
                        double tolerance, const char* what, const char* unit, double unit_scale) {
  const double off = measured.norm() - nominal.norm();
  if (std::abs(off) <= tolerance) return {};
  char text[240];
  std::snprintf(text, sizeof text,
                "the mean %s is %.4g %s from the %.6g %s expected (at most %.4g): the table was "
                "not where the step puts it, or the base moved",
                what, off / unit_scale, unit, nominal.norm() / unit_scale, unit,
                tolerance / unit_scale);
  return text;
}

std::size_t record_count(const MultipositionCalibrationStep& step) noexcept {
  return step.positions;
}

std::size_t record_count(const RateCalibrationStep&) noexcept {
  return 2 * rate_scheme().size();
}

std::size_t record_count(const StaticRecordStep&) noexcept {
  return 1;
}

Position rate_run_position(std::size_t run) {
  return rate_scheme().at(run / 2);
}

double rate_run_sign(std::size_t run) {
  return run % 2 == 0 ? 1.0 : -1.0;
}

Eigen::Vector3d specific_force_at(const Position& position, const alignment::Site& site) {
  return alignment::rest_input(c_bn_of(position), site).specific_force_b;
}

Eigen::Vector3d turning_rate_at(const Position& position, double rate,
                                const alignment::Site& site) {
  // The body axis about which a positive outer rate turns the IMU, from the attitudes a small
  // heading step apart (whatever the sign conventions of the mounting).
  constexpr double step = 1e-6;
  Position turned = position;
  turned.outer_rad += step;
  const Eigen::Vector3d axis_b =
      alignment::rotation_vector_from_dcm(c_bn_of(position).transpose() * c_bn_of(turned)) / step;
  const Eigen::Vector3d vertical_earth_rate(0.0, 0.0, alignment::earth_rate_n(site).z());
  return axis_b * rate + c_bn_of(position).transpose() * vertical_earth_rate;
}

std::vector<alignment::SensorObservation> multiposition_observations(
    const MultipositionCalibrationStep& step, std::span<const CalibrationPoint> points,
    const alignment::Site& site) {
  const std::vector<Position> scheme = multiposition_scheme(step.positions);
  std::vector<alignment::SensorObservation> out;
  for (const CalibrationPoint& p : points) {
    if (p.record < scheme.size())
      out.push_back(observation(specific_force_at(scheme[p.record], site), p));
  }
  return out;
}

std::vector<alignment::SensorObservation> rate_observations(
    const RateCalibrationStep& step, std::span<const CalibrationPoint> points,
    const alignment::Site& site) {
  std::vector<alignment::SensorObservation> out;
  const double rate = step.rate_dps * alignment::deg;
  for (const CalibrationPoint& p : points) {
    if (p.record >= record_count(step)) continue;
    out.push_back(observation(
        turning_rate_at(rate_run_position(p.record), rate_run_sign(p.record) * rate, site), p));
  }
  return out;
}

CoefficientSet triad_set(const alignment::SensorFit& fit, CoefficientKind kind,
                         const std::string& imu_serial, const std::string& step_name) {
  if (fit.status != alignment::Status::ok) {
    throw std::runtime_error(
        step_name + ": the triad fit failed: " + std::string(alignment::describe(fit.status)));
  }
  // With no degree of freedom left there is nothing to scale by: the sigmas stay NaN.
  const double scale = std::sqrt(fit.chi2_per_dof);
  CoefficientSet set;
  set.imu_serial = imu_serial;
  set.kind = kind;
  set.source = step_source(step_name);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    const auto i = static_cast<Eigen::Index>(axis);
    AxisCoefficients a;
    a.axis = axis;
    a.triad.bias = fit.model.bias(i);
    a.triad.bias_sigma = fit.bias_sigma(i) * scale;
    for (Eigen::Index j = 0; j < 3; ++j) {
      a.triad.k[j] = fit.model.k(i, j);
      a.triad.k_sigma[j] = fit.k_sigma(i, j) * scale;
    }
    a.triad.rms_residual = fit.rms_residual(i);
    a.triad.max_residual = fit.max_residual(i);
    set.axes.push_back(a);
  }
  return set;
}

CoefficientSet calibrate_multiposition(Bench& bench, const MultipositionCalibrationStep& step,
                                       CalibrationRecords& records) {
  const std::vector<Position> scheme = multiposition_scheme(step.positions);
  const double interval_s = 1.0 / bench.config().imu.rate_hz;
  bool prepared = false;
  for (std::size_t record = records.committed; record < scheme.size(); ++record) {
    if (!prepared) {
      // Powered and warm at the step's set point, from the first position not yet recorded.
      bench.move_to(scheme[record]);
      bench.set_sink({});
      bench.set_imu_power(true);
      bench.set_chamber(step.ambient_c, true);
      bench.hold(step.preheat_s);
      prepared = true;
    }
    bench.move_to(scheme[record]);
    const std::size_t samples = window_samples(step.dwell_s, bench.config().imu.rate_hz);
    RecordMeans means(interval_s, samples);
    Recording rec(bench, records.recording(record), means.sink());
    bench.collect(samples);
    rec.finish();
    const alignment::RestInput rest = alignment::rest_input(c_bn_of(scheme[record]), bench.site());
    const Eigen::Vector3d& f_b = rest.specific_force_b;
    const Eigen::Vector3d& w_b = rest.rate_b;
    // The samples first (none lost, all finite), then what they sensed.
    const CalibrationPoint point = means.point(record, means.specific_force(), f_b, step.name);
    refuse_if(input_fault(means.specific_force(), f_b, max_static_force_error_g * alignment::g0,
                          "specific force", "g", alignment::g0),
              record, step.name);
    refuse_if(
        input_fault(means.rate(), w_b, max_static_rate_error_dph * alignment::deg / alignment::hour,
                    "rate", "deg/h", alignment::deg / alignment::hour),
        record, step.name);
    commit(records, point);
  }
  const auto observations = multiposition_observations(step, records.done, bench.site());
  return triad_set(alignment::fit_sensor_model(observations), CoefficientKind::accelerometer_triad,
                   bench.config().imu.serial, step.name);
}

CoefficientSet calibrate_rate(Bench& bench, const RateCalibrationStep& step,
                              CalibrationRecords& records) {
  const double rate_hz = bench.config().imu.rate_hz;
  const double rate = step.rate_dps * alignment::deg;
  // Whole turns: the horizontal Earth rate, turning with the table, sums to zero over them.
  const double turns_s = static_cast<double>(step.revolutions) * 2.0 * std::numbers::pi / rate;
  const auto samples = static_cast<std::size_t>(std::llround(turns_s * rate_hz));
  bool prepared = false;
  for (std::size_t run = records.committed; run < record_count(step); ++run) {
    const Position at = rate_run_position(run);
    if (!prepared) {
      bench.move_to(at);
      bench.set_sink({});
      bench.set_imu_power(true);
      bench.set_chamber(step.ambient_c, true);
      bench.hold(step.preheat_s);
      prepared = true;
    }
    bench.move_to(at);
    bench.run_outer_rate(rate_run_sign(run) * rate);
    // The samples of the ramp still queued are drained before the record starts.
    bench.hold(1.0);
    RecordMeans means(1.0 / rate_hz, samples);
    Recording rec(bench, records.recording(run), means.sink());
    bench.collect(samples);
    rec.finish();
    bench.stop_outer();
    const Eigen::Vector3d truth = turning_rate_at(at, rate_run_sign(run) * rate, bench.site());
    const CalibrationPoint point = means.point(run, means.rate(), truth, step.name);
    refuse_if(input_fault(means.rate(), truth, max_rate_run_error * rate, "rate", "deg/s",
                          alignment::deg),
              run, step.name);
    commit(records, point);
  }
  const auto observations = rate_observations(step, records.done, bench.site());
  return triad_set(alignment::fit_sensor_model(observations), CoefficientKind::gyro_triad,
                   bench.config().imu.serial, step.name);
}

void run_static_record(Bench& bench, const StaticRecordStep& step, CalibrationRecords& records) {
  if (records.committed >= record_count(step)) return;
  const double rate_hz = bench.config().imu.rate_hz;
  const std::size_t samples = window_samples(step.duration_s, rate_hz);
  RecordMeans means(1.0 / rate_hz, samples);
  if (step.start == Start::cold) {
    // Unpowered and soaked at the set point, then recorded from power-on.
    bench.set_imu_power(false);
    bench.set_chamber(step.ambient_c, true);
    bench.move_to(step.position);
    bench.rest_turntable();
    bench.hold(step.cold_soak_s);
    bench.move_to(step.position);
    Recording rec(bench, records.recording(0), means.sink());
    bench.set_imu_power(true);
    bench.collect(samples);
    rec.finish();
  } else {
    bench.move_to(step.position);
    bench.set_sink({});
    bench.set_imu_power(true);
    bench.set_chamber(step.ambient_c, true);
    bench.hold(step.preheat_s);
    Recording rec(bench, records.recording(0), means.sink());
    bench.collect(samples);
    rec.finish();
  }
  commit(records, means.point(0, means.specific_force(),
                              specific_force_at(step.position, bench.site()), step.name));
}

}  // namespace procedures
