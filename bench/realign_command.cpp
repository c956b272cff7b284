// `bench realign`: a stored campaign's recordings aligned again with other coefficients, and
// the report of both side by side; the store is only read (docs/report-format.md).
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "alignment/units.hpp"
#include "bench/bench_setup.hpp"
#include "bench/campaign_session.hpp"
#include "bench/commands.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "procedures/campaign.hpp"
#include "procedures/store.hpp"
#include "procedures/store/coefficient_files.hpp"
#include "reports/realign.hpp"

namespace bench {
namespace {

namespace fs = std::filesystem;

struct RealignOptions {
  std::int64_t campaign = 0;
  std::string store;
  std::string coefficients;
  std::string bench;
  std::optional<double> accuracy_deg;
  std::string out;
  bool migrate = false;
};

void realign(const RealignOptions& o) {
  const auto wall_start = std::chrono::steady_clock::now();
  // Read (and so validate) the coefficients before anything else: a bad file names itself.
  const std::vector<procedures::CoefficientSet> sets =
      procedures::import_coefficients(o.coefficients);
  const procedures::Store store =
      open_store_to_read(o.store, o.migrate,
                         "add --migrate to migrate it in place (then older builds cannot open it)");
  const auto campaign = store.campaign(o.campaign);
  if (!campaign) {
    throw devices::InputError(o.store, "",
                              "holds no campaign " + std::to_string(o.campaign) + " (--campaign)");
  }
  // The campaign as it ran: its files' texts as stored, never today's files.
  const std::optional<procedures::SourceTexts> texts = procedures::texts_from_json(campaign->text);
  if (!texts) {
    throw devices::InputError(o.store, "",
                              "campaign " + std::to_string(o.campaign) +
                                  " has no stored campaign files to re-align by (a store of an "
                                  "older build)");
  }
  // The bench it ran on, as stored with it (its config and profiles), so that an edited or
  // removed bench file changes nothing; a given --bench replaces it.
  const fs::path bench_file = o.bench.empty() ? fs::path(campaign->bench_file) : fs::path(o.bench);
  const procedures::BenchSetup bench =
      bench_setup(o.bench.empty() ? devices::config::stored_bench_config(bench_file, *texts)
                                  : devices::config::load_bench_config(bench_file));
  const procedures::Campaign plan = procedures::load_campaign(campaign->file, bench, *texts);

  // An absolute path's parent is never empty: a bare store name is in the current directory.
  const fs::path store_dir = fs::absolute(o.store).parent_path();
  reports::ReportSources sources;
  sources.campaign = &plan;
  sources.dir = store_dir;
  // The framing, the site and the accuracy as the campaign stored them (schema version 5), else
  // the bench config's.
  const std::optional<procedures::ImuSetup> stored_imu = reports::stored_imu(*campaign);
  sources.imu = stored_imu ? &*stored_imu : &bench.imu;
  sources.site = std::isnan(campaign->latitude_deg)
                     ? alignment::Site{bench.latitude_rad, bench.height_m}
                     : alignment::Site{campaign->latitude_deg * alignment::deg, campaign->height_m};
  const double stored_accuracy =
      std::isnan(campaign->accuracy_deg) ? bench.imu.heading_accuracy_deg : campaign->accuracy_deg;
  sources.accuracy_deg = o.accuracy_deg.value_or(stored_accuracy);
  const reports::RealignReport report =
      reports::realign_campaign(store, o.campaign, sources, o.coefficients, sets);
  const fs::path out = o.out.empty() ? store_dir / ("realign-" + std::to_string(o.campaign) + "-" +
                                                    fs::path(o.coefficients).stem().string())
                                     : fs::path(o.out);
  for (const fs::path& file : reports::write_realign_report(report, out)) {
    std::cout << file.string() << '\n';
  }
  const std::chrono::duration<double> wall = std::chrono::steady_clock::now() - wall_start;
  std::cout << "realign: " << report.trials_realigned << " trials of campaign " << o.campaign
            << " re-aligned with " << o.coefficients << " in " << wall.count() << " s\n";
}

}  // namespace

void add_realign_command(CLI::App& app) {
  auto o = std::make_shared<RealignOptions>();
  CLI::App* cmd = app.add_subcommand(
      "realign",
      "Re-align a stored campaign's recordings with other coefficients and write the report of "
      "both side by side, changing nothing stored (docs/report-format.md)");
  cmd->add_option("--campaign", o->campaign, "Campaign id in the store")
      ->required()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--store", o->store, "Store file (DIR/bench.sqlite of a run; only read)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--migrate", o->migrate,
                "Migrate a store of an older schema version in place first (then older builds "
                "cannot open it); without it the store is only read, and an older one refused");
  cmd->add_option("--coefficients", o->coefficients,
                  "Coefficients file as `bench coefficients export` writes it (.yaml, .yml or "
                  ".json): its sets for the campaign's IMU")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--bench", o->bench,
                  "Bench config the campaign ran on, for its recordings' framing and the site "
                  "(default: the one stored with the campaign)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--accuracy", o->accuracy_deg,
                  "The IMU's specified heading accuracy [deg] for the series' verdicts (default: "
                  "the one stored with the campaign)")
      ->check(CLI::Range(1e-4, 10.0));
  cmd->add_option("--out", o->out,
                  "Directory of report.md and report.csv (default: realign-ID-STEM beside the "
                  "store, STEM the coefficients file's name without its extension)");
  cmd->callback([o] { realign(*o); });
}

}  // namespace bench
