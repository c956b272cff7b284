// `bench report`: a campaign's report again from its store, or a results CSV from elsewhere
// (another bench, a published table) tabulated the same way.
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "bench/commands.hpp"
#include "devices/input_error.hpp"
#include "procedures/store.hpp"
#include "reports/report.hpp"
#include "reports/results_csv.hpp"

namespace bench {
namespace {

namespace fs = std::filesystem;

struct ReportOptions {
  std::int64_t campaign = 0;
  std::string store;
  std::string results;
  std::string format = "all";
  std::string out;
};

reports::ReportFiles files_of(const std::string& format) {
  if (format == "all") return {};
  return reports::ReportFiles{format == "md", format == "csv", format == "json"};
}

// A file's directory, "." for a bare file name (fs::path("x").parent_path() is empty).
fs::path directory_of(const fs::path& file) {
  const fs::path dir = file.parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

void report(const ReportOptions& o) {
  reports::CampaignReport campaign_report;
  fs::path out;
  if (!o.results.empty()) {
    campaign_report = reports::read_results_csv(o.results);
    out = o.out.empty() ? directory_of(o.results) / "report" : fs::path(o.out);
  } else {
    const procedures::Store store(o.store);
    // Checked here so that an unknown id is a bad input (exit 2) naming the store.
    if (!store.campaign(o.campaign)) {
      throw devices::InputError(
          o.store, "", "holds no campaign " + std::to_string(o.campaign) + " (--campaign)");
    }
    // No campaign file: a series' table is its step's name (docs/report-format.md).
    campaign_report = reports::build_report(store, o.campaign);
    out = o.out.empty() ? directory_of(o.store) : fs::path(o.out);
  }
  for (const fs::path& file : reports::write_report(campaign_report, out, files_of(o.format))) {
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
  cmd->add_option("--format", o->format, "Which report files to write")
      ->check(CLI::IsMember({"md", "csv", "json", "all"}))
      ->capture_default_str();
  cmd->add_option("--out", o->out,
                  "Directory of report.* (default: the store's directory, or the CSV's "
                  "directory + /report)");
  cmd->callback([o] { report(*o); });
}

}  // namespace bench
