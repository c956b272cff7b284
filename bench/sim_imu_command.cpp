#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "alignment/attitude.hpp"
#include "bench/commands.hpp"
#include "bench/recordings.hpp"
#include "devices/sim/imu_model.hpp"
#include "procedures/enums.hpp"

namespace bench {
namespace {

struct SimImuOptions {
  double heading_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  double latitude_deg = 0.0;
  double height_m = 0.0;
  double duration_s = 300.0;
  double rate_hz = 200.0;
  std::string start_name = procedures::to_string(procedures::Start::warm);
  double preheat_s = 3600.0;
  double off_s = 10.0;
  double ambient_c = 20.0;
  std::uint64_t seed = 1;
  bool noise_free = false;
  CanLogOptions can;
  std::string out;
};

void run_sim_imu(const SimImuOptions& o) {
  const procedures::Start start = *procedures::from_name<procedures::Start>(o.start_name);
  using alignment::deg;
  const devices::sim::ImuErrorModel model =
      o.noise_free ? devices::sim::ImuErrorModel::ideal() : devices::sim::ImuErrorModel{};
  const alignment::Site site{o.latitude_deg * deg, o.height_m};
  devices::sim::ImuModel imu(model, site, o.rate_hz, o.seed, o.ambient_c);
  // As a campaign's series starts (docs/campaigns.md): cold after a soak at ambient; warm and
  // restart from a preheated IMU switched off (10 s for warm, then preheated again; --off for a
  // restart, then aligned at once). Warm and restart of a seed share their turn-on errors.
  imu.set_power(true);
  if (start != procedures::Start::cold) {
    imu.advance(o.preheat_s, o.ambient_c);
    imu.set_power(false);
    imu.advance(start == procedures::Start::warm ? 10.0 : o.off_s, o.ambient_c);
    imu.set_power(true);
    if (start == procedures::Start::warm) imu.advance(o.preheat_s, o.ambient_c);
  }

  const alignment::Euler truth{o.heading_deg * deg, o.pitch_deg * deg, o.roll_deg * deg};
  const Eigen::Matrix3d c_bn = alignment::dcm_from_euler(truth);
  const auto count = static_cast<std::size_t>(std::llround(o.duration_s * o.rate_hz));
  std::vector<alignment::ImuSample> samples;
  samples.reserve(count);
  for (std::size_t k = 0; k < count; ++k)
    samples.push_back(imu.sample(c_bn, o.ambient_c));
  write_recording(o.out, samples, o.can, o.rate_hz);
  std::cout << "wrote " << count << " samples (" << o.duration_s << " s at " << o.rate_hz << " Hz, "
            << o.start_name << " start, heading " << o.heading_deg << " deg, pitch " << o.pitch_deg
            << " deg, roll " << o.roll_deg << " deg, latitude " << o.latitude_deg << " deg) to "
            << o.out << '\n';
}

}  // namespace

void add_sim_imu_command(CLI::App& app) {
  auto options = std::make_shared<SimImuOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sim-imu", "Write a recording (CSV) of the simulated IMU at rest at an attitude");
  cmd->add_option("--heading", options->heading_deg, "True heading [deg], clockwise from north")
      ->required()
      ->check(CLI::Range(-360.0, 360.0));
  cmd->add_option("--pitch", options->pitch_deg, "True pitch [deg]")
      ->check(CLI::Range(-89.0, 89.0))
      ->capture_default_str();
  cmd->add_option("--roll", options->roll_deg, "True roll [deg]")
      ->check(CLI::Range(-180.0, 180.0))
      ->capture_default_str();
  add_site_options(*cmd, options->latitude_deg, options->height_m);
  cmd->add_option("--duration", options->duration_s, "Recorded time [s]")
      ->check(CLI::Range(1.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--rate", options->rate_hz, "Sample rate [Hz]")
      ->check(CLI::Range(10.0, 4000.0))
      ->capture_default_str();
  // The names of procedures::Start, as campaign files spell them (read as text: CLI11's own
  // to_string would meet procedures::to_string for the enumeration itself).
  std::vector<std::string> start_names;
  start_names.reserve(procedures::EnumNames<procedures::Start>::values.size());
  for (const auto& [value, name] : procedures::EnumNames<procedures::Start>::values)
    start_names.emplace_back(name);
  cmd->add_option("--start", options->start_name,
                  "cold: powered on at the start after a soak at ambient; warm: restarted and "
                  "preheated; restart: a preheated IMU switched off for --off, then recorded "
                  "from power-on")
      ->check(CLI::IsMember(start_names))
      ->capture_default_str();
  cmd->add_option("--preheat", options->preheat_s,
                  "Powered time before a warm start, or before a restart's switch-off [s]")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--off", options->off_s, "Unpowered time of a restart [s]")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  cmd->add_option("--ambient", options->ambient_c, "Air temperature [deg C]")
      ->check(CLI::Range(-40.0, 60.0))
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Random seed")->capture_default_str();
  cmd->add_flag("--noise-free", options->noise_free, "An ideal IMU: no errors, no noise");
  add_can_log_options(*cmd, options->can, true);
  cmd->add_option("--out", options->out,
                  "Output recording: .csv samples, or .log for the IMU's CAN frames (candump)")
      ->required();
  cmd->callback([options] { run_sim_imu(*options); });
}

}  // namespace bench
