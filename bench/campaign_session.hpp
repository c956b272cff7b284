#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "bench/bench_devices.hpp"
#include "devices/config/bench_config.hpp"
#include "procedures/bench_setup.hpp"
#include "procedures/campaign.hpp"
#include "procedures/plan.hpp"
#include "procedures/runner.hpp"
#include "procedures/store.hpp"
#include "reports/report.hpp"

namespace bench {

/// A bench config as campaigns use it: the config the devices are built from, and the plain
/// view of it that procedures and reports get (procedures::BenchSetup).
struct SessionBench {
  devices::config::BenchConfig config;
  procedures::BenchSetup setup;
};

/// Loads a bench config for campaigns. \throws devices::InputError as load_bench_config().
SessionBench load_session_bench(const std::filesystem::path& file);
/// The same for a config loaded already.
SessionBench session_bench(devices::config::BenchConfig config);

/// Opens a store that a command only reads (`bench report`, `bench realign`, `bench
/// coefficients export`, a dry run): read-only, so that it is never created, migrated or
/// written. With `migrate` an older store is migrated in place first (a writer's open), and
/// standard error says so. \throws procedures::StoreMigrationNeeded for an older store without
/// `migrate`, its message ending in `how_to_migrate`; what procedures::Store throws.
procedures::Store open_store_to_read(const std::filesystem::path& file, bool migrate,
                                     const std::string& how_to_migrate);

/// Says on standard error when opening `store` for writing migrated it: "bench: FILE: store
/// migrated from schema version 4 to 7".
void say_if_migrated(const procedures::Store& store);

/// The coefficient kinds `store` holds for the IMU `serial`: the calibrations a campaign there
/// need not make first.
std::set<procedures::CoefficientKind> stored_kinds(const procedures::Store& store,
                                                   const std::string& serial);

/// The campaign with the calibrations it needs first (procedures::with_calibrations), as a run
/// on a store holding the kinds `stored` would find them; the campaign's coefficients file
/// provides every kind too. \throws devices::InputError when a needed calibration has no source.
procedures::Campaign with_calibrations(const procedures::BenchSetup& bench,
                                       const procedures::Campaign& campaign,
                                       const std::set<procedures::CoefficientKind>& stored);

/// A plan as `bench run --dry-run --json` prints it and benchd's dry-run submission answers it:
/// {"steps": [{"index", "name", "kind", "units", "estimated_s", "details"}], "units",
/// "estimated_s"} (docs/daemon.md).
nlohmann::json plan_json(const procedures::Plan& plan);

/// Builds the report of the stored campaign `campaign_id` from `store` and writes it into
/// `report_dir` (docs/report-format.md): its recordings are under `dir`, and `campaign`, the
/// loaded campaign when there is one, serves only a campaign stored before schema version 5,
/// which kept no plan. \throws what reports::build_report() and write_report() throw
reports::CampaignReport write_campaign_report(const procedures::BenchSetup& bench,
                                              const procedures::Store& store,
                                              std::int64_t campaign_id,
                                              const procedures::Campaign* campaign,
                                              const std::filesystem::path& dir,
                                              const std::filesystem::path& report_dir);

/// One campaign on one bench, as `bench run` and benchd both run it: the bench's devices (the
/// simulators first, in this process, on a simulated bench), the campaign's runner over them
/// and the store, and its report afterwards.
class CampaignSession {
 public:
  /// Opens the devices of `bench` (time_scale as BenchDevices takes it). `bench` must outlive the
  /// session. \throws std::system_error when a link cannot be opened
  CampaignSession(const SessionBench& bench, double time_scale);

  /// The bench, for progress displays.
  procedures::Bench& bench() noexcept { return devices_.bench(); }

  /// Makes the runner of `campaign` over the bench and `store`, storing its recordings under
  /// `dir`; once per session. It records this build's version (bench/version.hpp) with the
  /// campaign; its policies and controls are the caller's to set.
  procedures::CampaignRunner& start(procedures::Store& store, procedures::Campaign campaign,
                                    const std::filesystem::path& dir,
                                    procedures::CampaignRunner::ProgressFn progress);

  /// Builds the report of the runner's campaign from `store` and writes it into `report_dir`
  /// (docs/report-format.md). \throws what reports::build_report() and write_report() throw
  reports::CampaignReport write_report(const procedures::Store& store,
                                       const std::filesystem::path& report_dir) const;

 private:
  const SessionBench& bench_;
  BenchDevices devices_;
  std::filesystem::path dir_;
  std::unique_ptr<procedures::CampaignRunner> runner_;
};

}  // namespace bench
