// `bench report`: a campaign's report again from its store, or a results CSV from elsewhere
// (another bench, a published table) tabulated the same way.
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "bench/bench_setup.hpp"
#include "bench/campaign_session.hpp"
#include "bench/commands.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "procedures/store.hpp"
#include "reports/exports.hpp"
#include "reports/report.hpp"
#include "reports/results_csv.hpp"

namespace bench {
namespace {

namespace fs = std::filesystem;

struct ReportOptions {
  std::int64_t campaign = 0;
  std::string store;
  std::string results;
  std::string bench;
  std::optional<double> accuracy_deg;
  bool samples = false;
  std::string format = "all";
  std::string out;
  bool migrate = false;
};

reports::ReportFiles files_of(const std::string& format) {
  if (format == "all") return {};
  return reports::ReportFiles{format == "md", format == "html", format == "csv", format == "json"};
}

// A file's directory, "." for a bare file name (fs::path("x").parent_path() is empty).
fs::path directory_of(const fs::path& file) {
  const fs::path dir = file.parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

void report(const ReportOptions& o) {
  reports::CampaignReport campaign_report;
  fs::path out;
  std::vector<fs::path> written;
  if (!o.results.empty()) {
    campaign_report = reports::read_results_csv(o.results);
    campaign_report.accuracy_deg = o.accuracy_deg.value_or(campaign_report.accuracy_deg);
    out = o.out.empty() ? directory_of(o.results) / "report" : fs::path(o.out);
  } else {
    const procedures::Store store = open_store_to_read(
        o.store, o.migrate,
        "add --migrate to migrate it in place (then older builds cannot open it)");
    // Checked here so that an unknown id is a bad input (exit 2) naming the store.
    const auto campaign = store.campaign(o.campaign);
    if (!campaign) {
      throw devices::InputError(
          o.store, "", "holds no campaign " + std::to_string(o.campaign) + " (--campaign)");
    }
    // The report is the store's: a campaign stored what it needs of its bench (schema version
    // 5), and no file read now changes it. A campaign of an older store takes the framing, the
    // site and the accuracy from a bench config: the one given, else the one it ran on when it is
    // still there; without one it has no cold-start traces.
    const std::optional<procedures::ImuSetup> stored_imu = reports::stored_imu(*campaign);
    std::optional<procedures::BenchSetup> bench;
    const fs::path bench_file =
        o.bench.empty() ? fs::path(campaign->bench_file) : fs::path(o.bench);
    if (!stored_imu) {
      if (!o.bench.empty() || fs::exists(bench_file)) {
        bench = bench_setup(devices::config::load_bench_config(bench_file));
      } else {
        std::cerr << "report: no bench config " << bench_file.string()
                  << " (--bench): no cold-start traces or samples\n";
      }
    }
    reports::ReportSources sources;
    sources.dir = directory_of(o.store);
    if (bench) {
      sources.imu = &bench->imu;
      sources.site = alignment::Site{bench->latitude_rad, bench->height_m};
    } else if (stored_imu) {
      sources.imu = &*stored_imu;
    }
    sources.accuracy_deg =
        o.accuracy_deg.value_or(bench ? bench->imu.heading_accuracy_deg : sources.accuracy_deg);
    campaign_report = reports::build_report(store, o.campaign, sources);
    out = o.out.empty() ? directory_of(o.store) : fs::path(o.out);
    if (o.samples) {
      if (sources.imu == nullptr) {
        throw devices::InputError(bench_file.string(), "",
                                  "does not exist: --samples needs the bench config (--bench)");
      }
      written = reports::write_trial_samples(store, o.campaign, sources, out);
    }
  }
  const auto files = reports::write_report(campaign_report, out, files_of(o.format));
  written.insert(written.begin(), files.begin(), files.end());
  for (const fs::path& file : written) {
    std::cout << file.string() << '\n';
  }
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "Write a campaign's report from its store, or tabulate a results CSV like one "
      "(docs/report-format.md)");
  // Exactly one source of trials: the group refuses both and neither.
  CLI::Option_group* source =
      cmd->add_option_group("source", "Where the trials come from (exactly one)");
  CLI::Option* campaign =
      source->add_option("--campaign", o->campaign, "Campaign id in the store (needs --store)")
          ->check(CLI::PositiveNumber);
  CLI::Option* results =
      source
          ->add_option("--results", o->results,
                       "Results CSV from elsewhere (another bench, a published table)")
          ->check(CLI::ExistingFile);
  source->require_option(1);
  CLI::Option* store =
      cmd->add_option("--store", o->store, "Store file (DIR/bench.sqlite of a run)")
          ->check(CLI::ExistingFile);
  campaign->needs(store);
  store->excludes(results);
  cmd->add_flag("--migrate", o->migrate,
                "Migrate a store of an older schema version in place first (then older builds "
                "cannot open it); without it the store is only read, and an older one refused")
      ->needs(store);
  cmd->add_option("--bench", o->bench,
                  "Bench config the campaign ran on, for a campaign of a store older than schema "
                  "version 5, which did not keep its recordings' framing, site and accuracy "
                  "(default: the one it ran on, if it is there)")
      ->check(CLI::ExistingFile)
      ->excludes(results);
  cmd->add_option(
         "--accuracy", o->accuracy_deg,
         "The IMU's specified heading accuracy [deg] for the series' verdicts of a results "
         "CSV or of a store older than schema version 5 (a newer one judges against the "
         "accuracy stored at run time; default: the bench config's "
         "imu.heading_accuracy_deg, else 0.05)")
      ->check(CLI::Range(1e-4, 10.0));
  cmd->add_flag("--samples", o->samples,
                "Also write every trial's samples as OUT/samples/STEP-NNN.csv")
      ->excludes(results);
  cmd->add_option("--format", o->format, "Which report files to write")
      ->check(CLI::IsMember({"md", "html", "csv", "json", "all"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out,
                  "Directory of report.* (default: the store's directory, or the CSV's "
                  "directory + /report)");
  cmd->callback([o] { report(*o); });
}

}  // namespace bench
