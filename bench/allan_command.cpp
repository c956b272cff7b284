// `bench allan`: the Allan deviation, noise terms, biases and in-run stability of a static
// recording, offline (docs/characterisation.md).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "alignment/attitude.hpp"
#include "alignment/earth.hpp"
#include "alignment/units.hpp"
#include "bench/bench_setup.hpp"
#include "bench/commands.hpp"
#include "bench/recordings.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "reports/characterisation.hpp"

namespace bench {
namespace {

using alignment::deg;
using alignment::hour;

struct AllanOptions {
  std::string input;
  std::string bench;
  std::optional<double> latitude_deg;
  double height_m = 0.0;
  std::vector<double> attitude_deg;  // heading, pitch, roll, or none
  double rate_hz = 200.0;
  CanLogOptions can;
  std::vector<double> taus_s;
  double averaging_s = 100.0;
  std::optional<double> warmup_band_ug;
  bool json = false;
};

using reports::accel_units;
using reports::deg_per_hour;
using reports::gyro_units;
using reports::micro_g;
using reports::SensorUnits;

void print_sensor(const SensorUnits& s, const std::vector<alignment::AllanPoint>& adev,
                  const std::array<alignment::NoiseTerms, 3>& terms) {
  std::printf("\n%s Allan deviation [%s]\n", s.name, s.adev_unit);
  std::printf("%12s %10s %12s %12s %12s %8s\n", "tau [s]", "clusters", "x", "y", "z", "+-");
  for (const alignment::AllanPoint& p : adev) {
    std::printf("%12.4g %10.0f %12.5g %12.5g %12.5g %7.1f%%\n", p.tau_s, p.clusters,
                p.adev.x() / s.adev_scale, p.adev.y() / s.adev_scale, p.adev.z() / s.adev_scale,
                100.0 * p.relative_error);
  }
  std::printf("%s noise terms (+- 1-sigma, @ the cluster time read at)\n", s.name);
  const auto row = [&](std::string label, const char* unit, double scale, auto member) {
    label += std::string(" [") + unit + "]";
    std::printf("  %-32s", label.c_str());
    std::printf(" %-26s %-26s %s\n", reports::term_text(terms[0].*member, scale).c_str(),
                reports::term_text(terms[1].*member, scale).c_str(),
                reports::term_text(terms[2].*member, scale).c_str());
  };
  std::printf("  %-32s %-26s %-26s %s\n", "", "x", "y", "z");
  row(s.random_walk, s.random_walk_unit, s.random_walk_scale, &alignment::NoiseTerms::random_walk);
  row("bias instability", s.adev_unit, s.adev_scale, &alignment::NoiseTerms::bias_instability);
  row(s.rate_random_walk, s.rate_random_walk_unit, s.rate_random_walk_scale,
      &alignment::NoiseTerms::rate_random_walk);
}

void print_text(const AllanOptions& o, const reports::StaticRecordFigures& f, double rate_hz,
                bool biases) {
  std::printf("%s: %zu samples, %.3f h at %g Hz", o.input.c_str(), f.samples, f.hours, rate_hz);
  if (f.rejected > 0) std::printf(", %zu left out", f.rejected);
  std::printf("\n");
  print_sensor(gyro_units, f.gyro_adev, f.gyro_terms);
  print_sensor(accel_units, f.accel_adev, f.accel_terms);
  std::printf("\n");
  const auto triple = [](const char* label, const Eigen::Vector3d& v, double scale,
                         const char* unit) {
    std::printf("%-36s %12.5g %12.5g %12.5g %s\n", label, v.x() / scale, v.y() / scale,
                v.z() / scale, unit);
  };
  if (biases) {
    triple("gyro bias", f.gyro_bias, deg_per_hour, "deg/h");
    triple("accel bias", f.accel_bias, micro_g, "micro-g");
  } else {
    std::printf("biases: not given without --attitude (the Earth rate and gravity in body axes)\n");
  }
  if (f.in_run_means >= 2) {
    char label[64];
    std::snprintf(label, sizeof label, "gyro in-run stability (%zu x %gs)", f.in_run_means,
                  o.averaging_s);
    triple(label, f.gyro_in_run_sigma, deg_per_hour, "deg/h 1-sigma");
    std::snprintf(label, sizeof label, "accel in-run stability (%zu x %gs)", f.in_run_means,
                  o.averaging_s);
    triple(label, f.accel_in_run_sigma, micro_g, "micro-g 1-sigma");
  }
  if (f.warmup && f.warmup->status == alignment::Status::ok) {
    std::printf("warm-up time %.0f s (band +-%g micro-g)%s\n", f.warmup->time_s, *o.warmup_band_ug,
                f.warmup->settled ? "" : ": not settled, a lower bound");
  }
  for (const std::string& w : f.warnings)
    std::printf("warning: %s\n", w.c_str());
}

void print_json(const AllanOptions& o, const reports::StaticRecordFigures& f,
                const reports::StaticRecordOptions& options, double rate_hz, bool biases) {
  nlohmann::ordered_json j = {{"input", o.input}, {"rate_hz", rate_hz}};
  j.update(reports::static_record_json(f, options, biases));
  std::cout << j.dump() << '\n';
}

void run_allan(const AllanOptions& o) {
  // The IMU's framing and rate, and the site: a bench config's, or the options'.
  std::optional<devices::ImuFraming> framing;  // a bench config's, else the options'
  double rate_hz = o.rate_hz;
  alignment::Site site;
  if (!o.bench.empty()) {
    const procedures::BenchSetup setup = bench_setup(devices::config::load_bench_config(o.bench));
    framing = setup.imu.framing;
    rate_hz = setup.imu.rate_hz;
    site = {setup.latitude_rad, setup.height_m};
    if (o.latitude_deg) site = {*o.latitude_deg * deg, o.height_m};
  } else {
    if (!o.latitude_deg) throw CLI::RequiredError("--latitude (or --bench)");
    site = {*o.latitude_deg * deg, o.height_m};
  }
  const auto read = [&](const std::function<void(const alignment::ImuSample&)>& on_sample) {
    if (framing) return read_recording(o.input, *framing, rate_hz, on_sample);
    return read_recording(o.input, o.can, rate_hz, on_sample);
  };

  // A CSV carries its time stamps: its rate is theirs (a lost sample still shows as an
  // irregular step); --rate is a .log's, whose frames carry only a counter. The record is read
  // twice then, its rate first, so that it is never held in memory (hours to days of samples).
  if (std::filesystem::path(o.input).extension() == ".csv") {
    double first_s = 0.0;
    double last_s = 0.0;
    std::size_t count = 0;
    read([&](const alignment::ImuSample& s) {
      if (count++ == 0) first_s = s.t_s;
      last_s = s.t_s;
    });
    if (count >= 2 && last_s > first_s) {
      rate_hz = static_cast<double>(count - 1) / (last_s - first_s);
    }
  }

  reports::StaticRecordOptions options;
  options.averaging_s = o.averaging_s;
  options.cluster_times_s = o.taus_s;
  if (o.warmup_band_ug) options.warmup_band_mps2 = *o.warmup_band_ug * micro_g;
  const bool biases = o.attitude_deg.size() == 3;
  if (biases) {
    const alignment::Euler attitude{o.attitude_deg[0] * deg, o.attitude_deg[1] * deg,
                                    o.attitude_deg[2] * deg};
    const alignment::RestInput rest =
        alignment::rest_input(alignment::dcm_from_euler(attitude), site);
    options.specific_force_b = rest.specific_force_b;
    options.rate_b = rest.rate_b;
  }
  reports::StaticRecordAccumulator accumulator(rate_hz, options);
  read([&](const alignment::ImuSample& s) { accumulator.add(s); });
  const reports::StaticRecordFigures f = accumulator.figures();
  // A cluster time asked for is a requirement: a record too short for it is an error.
  if (!f.unresolved_cluster_times_s.empty()) {
    const double tau = f.unresolved_cluster_times_s.front();
    char reason[200];
    std::snprintf(reason, sizeof reason,
                  "a record of %.3f h cannot resolve the cluster time %g s (--tau): it needs %zu "
                  "clusters, %.3f h",
                  f.hours, tau, alignment::min_allan_clusters,
                  static_cast<double>(alignment::min_allan_clusters) * tau / hour);
    throw devices::InputError(o.input, "", reason);
  }
  if (f.samples == 0) throw devices::InputError(o.input, "", "no usable samples");
  if (o.json) {
    print_json(o, f, options, rate_hz, biases);
  } else {
    print_text(o, f, rate_hz, biases);
  }
}

}  // namespace

void add_allan_command(CLI::App& app) {
  auto options = std::make_shared<AllanOptions>();
  CLI::App* cmd = app.add_subcommand(
      "allan",
      "Allan deviation, noise terms, biases and in-run stability of a static recording "
      "(offline, docs/characterisation.md)");
  cmd->add_option("--input", options->input,
                  "Recording: .csv samples (docs/recording-format.md) or a .log candump of the "
                  "IMU's CAN frames (docs/can-protocol.md)")
      ->required();
  CLI::Option* bench = cmd->add_option(
      "--bench", options->bench,
      "Bench config: the IMU's rate and CAN framing, and the site (instead of --rate, --can-id, "
      "--can-extended; --latitude still overrides the site)");
  bench->check(CLI::ExistingFile);
  cmd->add_option("--latitude", options->latitude_deg,
                  "Site latitude [deg], for the Earth rate (required without --bench)")
      ->check(CLI::Range(-89.0, 89.0));
  cmd->add_option("--height", options->height_m, "Site height above the ellipsoid [m]")
      ->check(CLI::Range(-500.0, 10000.0))
      ->capture_default_str();
  cmd->add_option("--attitude", options->attitude_deg,
                  "The IMU's heading, pitch and roll on the table [deg]: the biases are the mean "
                  "output less the Earth rate and gravity there (none without it)")
      ->expected(3)
      ->check(CLI::Range(-360.0, 360.0));
  CLI::Option* rate =
      cmd->add_option("--rate", options->rate_hz,
                      "IMU sample rate of a .log recording [Hz] (a .csv's is its time stamps')")
          ->check(CLI::Range(10.0, 4000.0))
          ->capture_default_str();
  add_can_log_options(*cmd, options->can, false);
  rate->excludes(bench);
  for (const char* name : {"--can-id", "--can-extended"})
    cmd->get_option(name)->excludes(bench);
  cmd->add_option("--tau", options->taus_s,
                  "A cluster time the record must resolve [s] (nine clusters of it), repeatable: "
                  "a record too short for one is an error")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--averaging", options->averaging_s, "Means of the in-run bias stability [s]")
      ->check(CLI::Range(0.01, 86400.0))
      ->capture_default_str();
  cmd->add_option("--warmup-band", options->warmup_band_ug,
                  "Cold records: the accelerometer band of the warm-up time [micro-g]")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", options->json, "Print one JSON object");
  cmd->callback([options] { run_allan(*options); });
}

}  // namespace bench
