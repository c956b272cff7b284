#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "alignment/fine_alignment.hpp"
#include "bench/commands.hpp"
#include "bench/recordings.hpp"
#include "devices/input_error.hpp"

namespace bench {
namespace {

using alignment::deg;

struct AlignOptions {
  std::string input;
  double latitude_deg = 0.0;
  double height_m = 0.0;
  double window_s = 300.0;
  double coarse_s = 60.0;
  double rate_hz = 200.0;
  CanLogOptions can;
  bool json = false;
};

/// Slope-bias indicators beyond three sigma say the accelerometers were still drifting.
constexpr double indicator_threshold_sigma = 3.0;

std::string failure_reason(const alignment::AlignmentResult& r,
                           std::span<const alignment::ImuSample> samples, const AlignOptions& o) {
  std::string reason(alignment::describe(r.status));
  if (r.status == alignment::Status::too_short && samples.size() >= 2) {
    const double span =
        samples.back().t_s - samples.front().t_s + (samples[1].t_s - samples[0].t_s);
    char detail[128];
    std::snprintf(detail, sizeof detail, " (%zu samples = %.3g s; the window is %.3g s)",
                  samples.size(), span, o.window_s);
    reason += detail;
  }
  return reason;
}

void print_text(const alignment::AlignmentResult& r) {
  const bool ramp =
      std::abs(r.slope_indicator) > indicator_threshold_sigma * r.slope_indicator_sigma;
  std::printf("heading  %10.4f deg   1-sigma %.4f deg\n", r.attitude.heading / deg,
              r.sigma.heading / deg);
  std::printf("pitch    %10.4f deg   1-sigma %.4f deg\n", r.attitude.pitch / deg,
              r.sigma.pitch / deg);
  std::printf("roll     %10.4f deg   1-sigma %.4f deg\n", r.attitude.roll / deg,
              r.sigma.roll / deg);
  std::printf("analytic heading %.4f deg; slope-bias indicator %+.4f deg (1-sigma %.4f deg): %s\n",
              r.analytic_heading / deg, r.slope_indicator / deg, r.slope_indicator_sigma / deg,
              ramp ? "the accelerometers were drifting (cold start?)" : "no accelerometer ramp");
  std::printf("%zu samples over %.3f s at %.1f Hz\n", r.samples, r.duration_s,
              1.0 / r.sample_interval_s);
}

void print_json(const alignment::AlignmentResult& r) {
  constexpr double dph = deg / alignment::hour;
  constexpr double micro_g = 1e-6 * alignment::g0;
  const nlohmann::json j = {
      {"heading_deg", r.attitude.heading / deg},
      {"pitch_deg", r.attitude.pitch / deg},
      {"roll_deg", r.attitude.roll / deg},
      {"heading_sigma_deg", r.sigma.heading / deg},
      {"pitch_sigma_deg", r.sigma.pitch / deg},
      {"roll_sigma_deg", r.sigma.roll / deg},
      {"coarse_heading_deg", r.coarse.heading / deg},
      {"analytic_heading_deg", r.analytic_heading / deg},
      {"slope_indicator_deg", r.slope_indicator / deg},
      {"slope_indicator_sigma_deg", r.slope_indicator_sigma / deg},
      {"gyro_drift_dph", {r.gyro_drift.x() / dph, r.gyro_drift.y() / dph, r.gyro_drift.z() / dph}},
      {"accel_bias_ug",
       {r.accel_bias.x() / micro_g, r.accel_bias.y() / micro_g, r.accel_bias.z() / micro_g}},
      {"samples", r.samples},
      {"duration_s", r.duration_s},
      {"sample_interval_s", r.sample_interval_s},
  };
  std::cout << j.dump() << '\n';
}

void run_align(const AlignOptions& o) {
  alignment::FineAlignmentConfig config;
  config.window_s = o.window_s;
  config.coarse_s = o.coarse_s;
  config.keep_history = false;
  // The whole recording is read and checked, but only the samples the alignment takes are kept
  // (the window from the first sample, counted from the first interval as alignment::align
  // counts them): a recording of any length aligns in the memory of its window.
  std::vector<alignment::ImuSample> samples;
  std::size_t needed = 0;  // known from the second sample on
  read_recording(o.input, o.can, o.rate_hz, [&](const alignment::ImuSample& s) {
    if (needed != 0 && samples.size() >= needed) return;
    samples.push_back(s);
    if (samples.size() == 2) {
      const double interval = samples[1].t_s - samples[0].t_s;
      // A first interval that is no interval fails the alignment whatever follows.
      // (1e15: a bound far above any window, below the range where the cast would overflow.)
      const double count = interval > 0.0 ? std::round(config.window_s / interval) : 2.0;
      needed = std::max<std::size_t>(2, static_cast<std::size_t>(std::min(count, 1e15)));
    }
  });
  const alignment::Site site{o.latitude_deg * deg, o.height_m};
  const alignment::AlignmentResult r = alignment::align(samples, site, config);
  if (r.status != alignment::Status::ok) {
    throw devices::InputError(o.input, "", failure_reason(r, samples, o));
  }
  if (o.json) {
    print_json(r);
  } else {
    print_text(r);
  }
}

}  // namespace

void add_align_command(CLI::App& app) {
  auto options = std::make_shared<AlignOptions>();
  CLI::App* cmd = app.add_subcommand("align", "Align a recording of an IMU at rest (offline)");
  cmd->add_option("--input", options->input,
                  "Recording: .csv samples (docs/recording-format.md) or a .log candump of the "
                  "IMU's CAN frames (docs/can-protocol.md)")
      ->required();
  add_site_options(*cmd, options->latitude_deg, options->height_m);
  cmd->add_option("--window", options->window_s, "Alignment time from the first sample [s]")
      ->check(CLI::Range(10.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--coarse", options->coarse_s, "Leading part for the analytic alignment [s]")
      ->check(CLI::Range(1.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--rate", options->rate_hz, "IMU sample rate of a .log recording [Hz]")
      ->check(CLI::Range(10.0, 4000.0))
      ->capture_default_str();
  add_can_log_options(*cmd, options->can, false);
  cmd->add_flag("--json", options->json, "Print one JSON object");
  cmd->callback([options] { run_align(*options); });
}

}  // namespace bench
