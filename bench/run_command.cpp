// `bench run`: one campaign in the foreground, on hardware or on the in-process simulators.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "bench/campaign_session.hpp"
#include "bench/commands.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "procedures/campaign.hpp"
#include "procedures/plan.hpp"
#include "procedures/runner.hpp"
#include "procedures/store.hpp"
#include "reports/report.hpp"

namespace bench {
namespace {

namespace fs = std::filesystem;

struct RunOptions {
  std::string campaign;
  std::string bench = "configs/bench.sim.yaml";
  std::string out;
  double time_scale = 0.0;
  bool dry_run = false;
  bool json = false;
};

// The runner a SIGINT/SIGTERM stops (at its next wait; the handler only sets an atomic).
std::atomic<procedures::CampaignRunner*> running{nullptr};

extern "C" void on_stop_signal(int /*signal*/) {
  if (procedures::CampaignRunner* r = running.load()) r->request_stop();
}

std::string clock_text(double seconds) {
  if (!std::isfinite(seconds)) return "--";
  return procedures::format_duration(seconds);
}

// One progress line: a refreshed line on a terminal, one line per change in a log.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool quiet) : tty_(::isatty(STDERR_FILENO) == 1), quiet_(quiet) {}
  ~ProgressPrinter() {
    if (tty_ && printed_) std::cerr << '\n';
  }
  ProgressPrinter(const ProgressPrinter&) = delete;
  ProgressPrinter& operator=(const ProgressPrinter&) = delete;

  void operator()(const procedures::Progress& p) {
    if (quiet_) return;
    const std::size_t step = std::min(p.step_index + 1, p.step_count);
    char line[256];
    std::snprintf(line, sizeof line,
                  "step %zu/%zu %-24s | %zu/%zu trials+records | bench %s | wall %s | ETA %s", step,
                  p.step_count, p.step_name.c_str(), p.units_done, p.units_total,
                  clock_text(p.bench_s).c_str(), clock_text(p.wall_s).c_str(),
                  clock_text(p.eta_wall_s).c_str());
    if (tty_) {
      std::cerr << '\r' << line << "\x1b[K" << std::flush;
      printed_ = true;
    } else if (p.units_done != last_units_ || p.step_index != last_step_) {
      std::cerr << line << '\n';
      last_units_ = p.units_done;
      last_step_ = p.step_index;
    }
  }

 private:
  bool tty_;
  bool quiet_;
  bool printed_ = false;
  std::size_t last_units_ = static_cast<std::size_t>(-1);
  std::size_t last_step_ = static_cast<std::size_t>(-1);
};

void dry_run(const RunOptions& o, const procedures::BenchSetup& bench,
             const procedures::Campaign& full) {
  const procedures::Plan plan = procedures::make_plan(full, bench);
  if (!o.json) {
    // When it would end if started now, in the bench PC's local time: what decides whether it
    // fits the night.
    const std::time_t end =
        std::time(nullptr) + static_cast<std::time_t>(std::llround(plan.estimated_s));
    std::tm local{};
    ::localtime_r(&end, &local);
    char when[64];
    std::strftime(when, sizeof when, "%a %Y-%m-%d %H:%M", &local);
    std::cout << "campaign " << full.name << " on " << bench.file << " (IMU "
              << devices::printable(bench.imu.serial) << "): valid\n"
              << procedures::format_plan(plan) << "started now, it would end about " << when
              << " (real hardware)\n";
    return;
  }
  nlohmann::json printed = plan_json(plan);
  printed["campaign"] = full.name;
  printed["bench"] = bench.file;
  std::cout << printed.dump(2) << '\n';
}

void run(const RunOptions& o) {
  const SessionBench bench = load_session_bench(o.bench);
  const procedures::Campaign campaign = procedures::load_campaign(o.campaign, bench.setup);
  const fs::path out = o.out.empty() ? fs::path("out") / campaign.name : fs::path(o.out);
  if (!bench.config.simulation && o.time_scale != 0.0) {
    throw devices::InputError(o.bench, "",
                              "--time-scale applies to a simulated bench (one with `simulation`)");
  }
  const fs::path store_file = out / "bench.sqlite";
  const std::string& serial = bench.setup.imu.serial;

  // The campaign with the calibrations it needs first, as a run into `out` would find them (a
  // needed calibration without a source is refused before anything is created).
  if (o.dry_run) {
    // A dry run only reads: an existing store is opened read-only, never created or migrated.
    std::set<procedures::CoefficientKind> stored;
    if (fs::exists(store_file)) {
      stored = stored_kinds(
          open_store_to_read(store_file, false,
                             "`bench run` without --dry-run migrates it (a writer's open)"),
          serial);
    }
    dry_run(o, bench.setup, with_calibrations(bench.setup, campaign, stored));
    return;
  }
  // The run writes: an existing store is opened for writing (and so migrated) at once.
  std::optional<procedures::Store> store;
  if (fs::exists(store_file)) {
    store.emplace(store_file);
    say_if_migrated(*store);
  }
  with_calibrations(bench.setup, campaign,
                    store ? stored_kinds(*store, serial) : std::set<procedures::CoefficientKind>{});
  fs::create_directories(out);
  if (!store) store.emplace(store_file);
  CampaignSession session(bench, o.time_scale);
  ProgressPrinter printer(o.json);
  procedures::CampaignRunner& runner = session.start(
      *store, campaign, out, [&printer](const procedures::Progress& p) { printer(p); });
  running = &runner;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  // A run that ends in error or is interrupted still writes its report (what was done, and
  // the events that say why it stopped); the error then ends the command.
  std::exception_ptr failure;
  try {
    runner.run();
  } catch (...) {
    failure = std::current_exception();
  }
  running = nullptr;
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const std::int64_t id = runner.campaign_id();
  if (id == 0 && failure) std::rethrow_exception(failure);  // refused before it was stored
  std::optional<reports::CampaignReport> report;
  try {
    report = session.write_report(*store, out);
  } catch (const std::exception& e) {
    // What stopped the run (a full disk, say) is the error to show; the report failing too is
    // its consequence, said first.
    if (!failure) throw;
    std::cerr << "bench: no report: " << e.what() << '\n';
    std::rethrow_exception(failure);
  }
  const procedures::CampaignRecord& c = report->campaign;
  if (o.json) {
    std::cout << nlohmann::json{{"campaign_id", id},
                                {"state", procedures::to_string(c.state)},
                                {"store", (out / "bench.sqlite").string()},
                                {"report", (out / "report.json").string()},
                                {"bench_duration_s", c.bench_duration_s},
                                {"wall_duration_s", c.wall_duration_s}}
                     .dump()
              << '\n';
  } else {
    if (c.state == procedures::CampaignState::running) {
      // Interrupted: no durations are stored until the campaign ends, so say what happened.
      std::cout << "campaign " << id << " interrupted after " << store->trials(id).size()
                << " trials: the bench was stopped safely, and the same command resumes it";
    } else {
      std::cout << "campaign " << id << " " << procedures::to_string(c.state) << ": "
                << procedures::format_duration(c.bench_duration_s) << " on the bench in "
                << procedures::format_duration(c.wall_duration_s);
      if (c.wall_duration_s > 0) {
        std::cout << " (" << std::llround(c.bench_duration_s / c.wall_duration_s) << "x)";
      }
    }
    std::cout << "\nreport: " << (out / "report.html").string()
              << ", report.md, report.csv, report.json, figures/\n";
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run",
      "Run a campaign in the foreground and write its store, recordings and report; an "
      "interrupted run of the same campaign in the same --out is resumed");
  cmd->add_option("campaign", o->campaign, "Campaign file (configs/campaigns/*.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--bench", o->bench,
                  "Bench config; the default one runs the simulators in this process")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", o->out,
                  "Directory of the store (bench.sqlite), recordings/ and report.* "
                  "(default: out/CAMPAIGN-NAME)");
  cmd->add_option("--time-scale", o->time_scale,
                  "Simulated bench: at most this many simulated seconds per real second "
                  "(0: as fast as it keeps up); results do not depend on it")
      ->check(CLI::Range(0.0, 1e9))
      ->capture_default_str();
  cmd->add_flag("--dry-run", o->dry_run,
                "Validate the campaign against the bench and print its plan and duration on "
                "real hardware; moves nothing");
  cmd->add_flag("--json", o->json, "Machine-readable output (the plan, or the run's summary)");
  cmd->callback([o] { run(*o); });
}

}  // namespace bench
