// The simulator's truth for checking what the bench found: the accelerometer bias of the
// simulated IMU through a cold start, straight from its error model (never seen by the bench).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "alignment/earth.hpp"
#include "devices/sim/imu_model.hpp"

namespace campaign_test {

/// The bias of the shipped IMU model (docs/imu-model.md) once a second after a cold start in
/// still air at `ambient_c`: the thermal bias at the sensor's temperature (which self-heating
/// raises) plus the warm-up transient, without the constant turn-on bias. Body frame [m/s^2].
/// The warm-up is the nominal one (no turn-on spread of its amplitude or time constant): what a
/// calibration from several cold starts estimates.
struct BiasHistory {
  std::vector<double> t_s;
  std::vector<double> temp_c;  ///< the sensor's temperature
  std::vector<Eigen::Vector3d> bias;
};

inline BiasHistory cold_start_bias(double ambient_c, double seconds, const alignment::Site& site) {
  devices::sim::ImuErrorModel model;
  model.warmup_amplitude_spread = 0.0;
  model.warmup_tau_spread = 0.0;
  devices::sim::ImuModel imu(model, site, 200.0, 1, ambient_c);
  imu.set_power(true);
  BiasHistory h;
  for (int k = 0; k <= static_cast<int>(seconds); ++k) {
    if (k > 0) imu.advance(1.0, ambient_c);
    h.t_s.push_back(imu.time_on_s());
    h.temp_c.push_back(imu.sensor_temp_c());
    h.bias.push_back(imu.thermal_bias(imu.sensor_temp_c()) + imu.warmup_bias());
  }
  return h;
}

/// The least-squares rate of change of `values` over `t` (the slope of a straight line fit).
inline Eigen::Vector3d fitted_rate(const std::vector<double>& t,
                                   const std::vector<Eigen::Vector3d>& values) {
  double mean_t = 0.0;
  Eigen::Vector3d mean_v = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < t.size(); ++i) {
    mean_t += t[i];
    mean_v += values[i];
  }
  mean_t /= static_cast<double>(t.size());
  mean_v /= static_cast<double>(t.size());
  double stt = 0.0;
  Eigen::Vector3d stv = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < t.size(); ++i) {
    stt += (t[i] - mean_t) * (t[i] - mean_t);
    stv += (t[i] - mean_t) * (values[i] - mean_v);
  }
  return stv / stt;
}

}  // namespace campaign_test
