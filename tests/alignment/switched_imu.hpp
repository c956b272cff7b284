#pragma once

#include <cstdint>
#include <vector>

#include "alignment/attitude.hpp"
#include "alignment/compensation.hpp"
#include "alignment/earth.hpp"
#include "alignment/warmup.hpp"
#include "devices/sim/imu_model.hpp"
#include "tests/alignment/simulated_recording.hpp"

namespace bench_test {

/// A simulated IMU switched the way a bench switches it, keeping the power history a bench
/// keeps (procedures::Bench::power_history): from construction, what came before unknown.
class SwitchedImu {
 public:
  /// An unpowered IMU soaked at `ambient_c`.
  SwitchedImu(const devices::sim::ImuErrorModel& model, const alignment::Site& site, double rate_hz,
              std::uint64_t seed, double ambient_c)
      : imu_(model, site, rate_hz, seed, ambient_c) {}

  /// Unpowered (switched off if on) for `duration_s` with the air at `ambient_c`.
  void off(double duration_s, double ambient_c) {
    power(false);
    imu_.advance(duration_s, ambient_c);
    since_s_ += duration_s;
  }
  /// Powered (switched on if off) for `duration_s` without recording.
  void on(double duration_s, double ambient_c) {
    power(true);
    imu_.advance(duration_s, ambient_c);
    since_s_ += duration_s;
  }
  /// Powered (switched on if off) and recorded at rest at `attitude` for `duration_s`.
  std::vector<alignment::ImuSample> record(double duration_s, const alignment::Euler& attitude,
                                           double ambient_c) {
    power(true);
    std::vector<alignment::ImuSample> s = record_at_rest(imu_, attitude, duration_s, ambient_c);
    if (!s.empty() && first_after_on_) power_on_temp_c_ = s.front().temp_c;
    first_after_on_ = false;
    since_s_ += duration_s;
    return s;
  }

  /// How the IMU was switched before its last power-on.
  const alignment::PowerHistory& history() const { return at_power_on_; }
  /// The temperature it read at its last power-on (its first sample's) [deg C].
  double power_on_temp_c() const { return power_on_temp_c_; }
  /// The argument eq. 16 takes for a window after the last power-on.
  alignment::WarmupArgument argument(const alignment::WarmupCompensation& set) const {
    return {alignment::warmup_left(at_power_on_, set.thermal), power_on_temp_c_};
  }
  devices::sim::ImuModel& model() { return imu_; }

  /// A record's bins against the time since power-on, as a slope calibration bins them: the
  /// error less `f_b` (what it must sense) and less eq. 15 of `known`.
  static alignment::WarmupRecord bins(const std::vector<alignment::ImuSample>& samples,
                                      const Eigen::Vector3d& f_b,
                                      const alignment::ImuCompensation& known,
                                      const SwitchedImu& from, double bin_s) {
    alignment::BiasBins b(alignment::CalibrationArgument::time_since_power_on, {bin_s, 50});
    const double interval =
        (samples.back().t_s - samples.front().t_s) / static_cast<double>(samples.size() - 1);
    b.add(samples, interval, f_b, known);
    alignment::WarmupRecord r;
    r.history = from.history();
    r.ambient_c = from.power_on_temp_c();
    for (const auto& [key, bin] : b.bins()) {
      if (bin.count < 50) continue;
      const auto n = static_cast<double>(bin.count);
      r.bins.push_back({bin.argument_sum / n, bin.error_sum / n, n});
    }
    return r;
  }

 private:
  void power(bool on) {
    if (on == imu_.powered()) return;
    // The interval that ends now; the first began at construction, the bench's first sight.
    history_.intervals_s.push_back(imu_.powered() ? since_s_ : -since_s_);
    since_s_ = 0.0;
    imu_.set_power(on);
    if (on) {
      at_power_on_ = history_;
      first_after_on_ = true;
    }
  }

  devices::sim::ImuModel imu_;
  alignment::PowerHistory history_;
  alignment::PowerHistory at_power_on_;
  double since_s_ = 0.0;
  bool first_after_on_ = false;
  double power_on_temp_c_ = 0.0;
};

/// Eq. 15 as a calibration over the whole range would fit it: a cubic per axis through the
/// model's thermal bias, sampled every 0.01 deg C over -40..60 deg C (what is left is the
/// cubic's misfit of the model's sinh, as on the bench).
inline alignment::ImuCompensation eq15_of(const devices::sim::ImuErrorModel& model,
                                          const alignment::Site& site) {
  const devices::sim::ImuModel imu(model, site, 100.0, 1, 20.0);
  std::vector<double> t;
  std::array<std::vector<double>, 3> b;
  for (int i = 0; i <= 10000; ++i) {
    t.push_back(-40.0 + 0.01 * i);
    const Eigen::Vector3d bias = imu.thermal_bias(t.back());
    for (Eigen::Index k = 0; k < 3; ++k)
      b[static_cast<std::size_t>(k)].push_back(bias(k));
  }
  alignment::ImuCompensation c;
  c.temperature.emplace();
  for (std::size_t k = 0; k < 3; ++k)
    (*c.temperature)[k] = alignment::fit_cubic(t, b[k]).cubic;
  return c;
}

/// A slope calibration as calibrate-slope runs it (procedures/calibration.cpp), on one IMU at
/// rest level: at each ambient, `cold_starts` cold starts after an unpowered soak, each recorded
/// for record_s, then one restart per off time, each recorded for restart_s.
struct SlopeCalibrationPlan {
  std::vector<double> ambients_c{0.0, 20.0, 40.0};
  int cold_starts = 2;
  std::vector<double> off_s{10.0, 300.0, 1200.0, 3600.0};
  double soak_s = 14400.0;
  double record_s = 1800.0;
  double restart_s = 600.0;
  double rate_hz = 50.0;  ///< the information is in the bias against time: 50 Hz is enough
  double bin_s = 2.0;     ///< calibrate-slope's
};

inline std::vector<alignment::WarmupRecord> slope_calibration_records(
    const devices::sim::ImuErrorModel& model, const alignment::Site& site, std::uint64_t seed,
    const SlopeCalibrationPlan& plan, const alignment::ImuCompensation& known = {}) {
  const alignment::Euler level{0.0, 0.0, 0.0};
  const Eigen::Vector3d f_b =
      alignment::dcm_from_euler(level).transpose() * alignment::static_specific_force_n(site);
  SwitchedImu imu(model, site, plan.rate_hz, seed, plan.ambients_c.front());
  std::vector<alignment::WarmupRecord> records;
  for (const double ambient : plan.ambients_c) {
    for (int i = 0; i < plan.cold_starts; ++i) {
      imu.off(plan.soak_s, ambient);
      records.push_back(SwitchedImu::bins(imu.record(plan.record_s, level, ambient), f_b, known,
                                          imu, plan.bin_s));
    }
    for (const double off : plan.off_s) {
      imu.off(off, ambient);
      records.push_back(SwitchedImu::bins(imu.record(plan.restart_s, level, ambient), f_b, known,
                                          imu, plan.bin_s));
    }
  }
  return records;
}

}  // namespace bench_test
