#include "devices/sim/can_imu.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

namespace devices::sim {

SimulatedCanImu::SimulatedCanImu(const ImuErrorModel& model, const alignment::Site& site,
                                 double rate_hz, std::uint64_t seed, const ImuEnvironment& world,
                                 FrameSink bus, const can::ImuFraming& framing)
    : imu_(model, site, rate_hz, seed, world.air_temp_c()),
      world_(world),
      bus_(std::move(bus)),
      framing_(framing),
      faults_({}, seed ^ 0x5eedf417ULL),
      from_angles_(world.table_angles()),
      last_c_bn_(alignment::dcm_from_euler(world.table_angles())),
      last_angles_(world.table_angles()) {}

void SimulatedCanImu::advance_to(double t_s) {
  // The world is already at t_s; the samples since the last call see the table turn from its
  // angles then to its angles now at a constant rate, so that a rate run senses its rate
  // sample by sample, whatever the caller's step.
  const alignment::Euler to = world_.table_angles();
  const double from_s = from_s_;
  const alignment::Euler from = from_angles_;
  from_angles_ = to;
  from_s_ = t_s;
  while (true) {
    const bool powered = world_.imu_powered();
    if (powered != imu_.powered()) {
      imu_.set_power(powered);
      quantizer_.reset();
      last_c_bn_ = alignment::dcm_from_euler(to);
      last_angles_ = to;
    }
    if (!powered) {
      if (t_s > now_s_) imu_.advance(t_s - now_s_, world_.air_temp_c());
      now_s_ = std::max(now_s_, t_s);
      return;
    }
    // A nanosecond of slack: t_s is often a sum of steps, and the last sample is due at it.
    if (now_s_ + imu_.interval_s() > t_s + 1e-9) return;
    now_s_ += imu_.interval_s();
    const double span = t_s - from_s;
    const double f = span > 0.0 ? std::clamp((now_s_ - from_s) / span, 0.0, 1.0) : 1.0;
    emit_sample(interpolated(from, to, f));
  }
}

alignment::Euler SimulatedCanImu::interpolated(const alignment::Euler& from,
                                               const alignment::Euler& to, double f) {
  // The world keeps a continuous axis' angle small by whole turns now and then: such a jump
  // (of at least 64 turns) is no motion.
  const auto step = [f](double a, double b) {
    double d = b - a;
    if (std::abs(d) > 64.0 * std::numbers::pi) d = std::remainder(d, 2.0 * std::numbers::pi);
    return a + f * d;
  };
  return {step(from.heading, to.heading), step(from.pitch, to.pitch), step(from.roll, to.roll)};
}

void SimulatedCanImu::emit_sample(const alignment::Euler& angles) {
  const bool still = angles.heading == last_angles_.heading && angles.pitch == last_angles_.pitch &&
                     angles.roll == last_angles_.roll;
  const Eigen::Matrix3d c_bn = still ? last_c_bn_ : alignment::dcm_from_euler(angles);
  last_angles_ = angles;
  const alignment::ImuSample s = imu_.sample(last_c_bn_, c_bn, world_.air_temp_c());
  last_c_bn_ = c_bn;
  const auto counter = static_cast<std::uint32_t>(std::llround(s.t_s / imu_.interval_s()));
  const std::uint8_t status = can::imu_status::powered_up | can::imu_status::bit_passed;
  const can::SampleFrames frames = can::encode(quantizer_.next(s, counter, status), framing_);
  if (silent_samples_ > 0) {
    --silent_samples_;
    ++silenced_;
    return;
  }
  out_.clear();
  faults_.apply(frames, out_);
  for (const can::Frame& f : out_) {
    if (bus_(f)) {
      ++send_errors_;
    } else {
      ++frames_sent_;
    }
  }
}

}  // namespace devices::sim
