#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "alignment/attitude.hpp"
#include "devices/can/imu_protocol.hpp"
#include "devices/can/transport.hpp"
#include "devices/sim/frame_faults.hpp"
#include "devices/sim/imu_model.hpp"

namespace devices::sim {

/// What the simulated IMU senses of the simulated world: the table's attitude, the chamber's
/// air and the relay that powers it.
class ImuEnvironment {
 public:
  virtual ~ImuEnvironment() = default;
  /// The turntable's true axis angles as the IMU's heading, pitch and roll (the mounting
  /// convention of docs/device-profiles.md; C_b^n = alignment::dcm_from_euler of them), a
  /// continuous axis unwrapped [rad].
  virtual alignment::Euler table_angles() const = 0;
  /// Air temperature around the IMU [deg C].
  virtual double air_temp_c() const = 0;
  /// Whether the IMU's power is on.
  virtual bool imu_powered() const = 0;
};

/// Where the simulated IMU puts its frames: a transport's send(), a socketcand server's
/// broadcast(). An error is counted, never retried.
using FrameSink = std::function<std::error_code(const can::Frame&)>;

/// The simulated IMU on a CAN bus: the IMU model driven by the world, its samples quantized and
/// framed as the real unit does (docs/can-protocol.md) and sent to a frame sink, with faults
/// injected on demand. It emits nothing while unpowered; every power-on starts a fresh turn-on
/// (drift, bias, warm-up) and restarts the counter. Time comes from the caller (advance_to),
/// which runs it on the project's clock; the sample counter, not the arrival time, dates a
/// sample, so any speed-up leaves the data unchanged.
class SimulatedCanImu {
 public:
  SimulatedCanImu(const ImuErrorModel& model, const alignment::Site& site, double rate_hz,
                  std::uint64_t seed, const ImuEnvironment& world, FrameSink bus,
                  const can::ImuFraming& framing);

  /// Advances the IMU to `t_s` seconds on the simulation's clock: a thermal step while
  /// unpowered, one sample per interval while powered.
  void advance_to(double t_s);

  /// Injects frame faults at these rates from now on.
  void set_fault_rates(const FrameFaultRates& rates) { faults_.set_rates(rates); }
  /// Goes silent (bus-off) for a time: samples go on being made but none is sent.
  void go_silent(double duration_s) {
    silent_samples_ = static_cast<std::uint64_t>(std::llround(duration_s / imu_.interval_s()));
  }

  /// Faults injected so far.
  const InjectedFaults& injected() const { return faults_.injected(); }
  /// Samples made while silent (never sent).
  std::uint64_t silenced_samples() const { return silenced_; }
  /// Frames sent, and frames the transport refused (full buffer, no peer).
  std::uint64_t frames_sent() const { return frames_sent_; }
  std::uint64_t send_errors() const { return send_errors_; }
  /// The IMU model, for truth in tests.
  const ImuModel& model() const { return imu_; }

 private:
  // The table's angles the fraction `f` of the way from `from` to `to`.
  static alignment::Euler interpolated(const alignment::Euler& from, const alignment::Euler& to,
                                       double f);
  // Emits the sample that ends with the table at `angles`.
  void emit_sample(const alignment::Euler& angles);

  ImuModel imu_;
  const ImuEnvironment& world_;
  FrameSink bus_;
  can::ImuFraming framing_;
  can::IncrementQuantizer quantizer_;
  FrameFaultInjector faults_;
  double now_s_ = 0.0;
  // The table's angles at the last call of advance_to(), and its time.
  alignment::Euler from_angles_{};
  double from_s_ = 0.0;
  std::uint64_t silent_samples_ = 0;                         // samples still to be kept off the bus
  Eigen::Matrix3d last_c_bn_ = Eigen::Matrix3d::Identity();  // of the last sample's end
  alignment::Euler last_angles_{};                           // the angles it came from
  std::vector<can::Frame> out_;
  std::uint64_t silenced_ = 0;
  std::uint64_t frames_sent_ = 0;
  std::uint64_t send_errors_ = 0;
};

}  // namespace devices::sim
