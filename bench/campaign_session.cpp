#include "bench/campaign_session.hpp"

#include <iostream>
#include <stdexcept>
#include <utility>

#include "bench/bench_setup.hpp"
#include "bench/version.hpp"
#include "devices/text.hpp"

namespace bench {

SessionBench load_session_bench(const std::filesystem::path& file) {
  return session_bench(devices::config::load_bench_config(file));
}

SessionBench session_bench(devices::config::BenchConfig config) {
  procedures::BenchSetup setup = bench_setup(config);
  return SessionBench{std::move(config), std::move(setup)};
}

procedures::Store open_store_to_read(const std::filesystem::path& file, bool migrate,
                                     const std::string& how_to_migrate) {
  if (migrate) {
    // Never created here: a missing store is refused below like any other.
    if (std::filesystem::exists(file)) {
      const procedures::Store writer(file);
      say_if_migrated(writer);
    }
  }
  try {
    return procedures::Store(file, procedures::StoreAccess::read);
  } catch (const procedures::StoreMigrationNeeded& e) {
    throw procedures::StoreMigrationNeeded(std::string(e.what()) + ": " + how_to_migrate,
                                           e.version());
  }
}

void say_if_migrated(const procedures::Store& store) {
  if (store.opened_version() == 0 || store.opened_version() == procedures::Store::schema_version())
    return;
  std::cerr << "bench: " << devices::printable(store.file().string())
            << ": store migrated from schema version " << store.opened_version() << " to "
            << procedures::Store::schema_version() << '\n';
}

std::set<procedures::CoefficientKind> stored_kinds(const procedures::Store& store,
                                                   const std::string& serial) {
  std::set<procedures::CoefficientKind> kinds;
  for (const auto& [kind, name] : procedures::EnumNames<procedures::CoefficientKind>::values) {
    if (store.latest_coefficients(serial, kind).has_value()) kinds.insert(kind);
  }
  return kinds;
}

procedures::Campaign with_calibrations(const procedures::BenchSetup& bench,
                                       const procedures::Campaign& campaign,
                                       const std::set<procedures::CoefficientKind>& stored) {
  return procedures::with_calibrations(campaign, bench, [&](procedures::CoefficientKind k) {
    return stored.count(k) != 0 || campaign.coefficients_file.has_value();
  });
}

nlohmann::json plan_json(const procedures::Plan& plan) {
  nlohmann::json steps = nlohmann::json::array();
  for (const procedures::PlannedStep& s : plan.steps) {
    steps.push_back({{"index", s.index},
                     {"name", s.name},
                     {"kind", s.kind},
                     {"units", s.units},
                     {"estimated_s", s.estimated_s},
                     {"details", s.details}});
  }
  return {{"steps", steps}, {"units", plan.units}, {"estimated_s", plan.estimated_s}};
}

reports::CampaignReport write_campaign_report(const procedures::BenchSetup& bench,
                                              const procedures::Store& store,
                                              std::int64_t campaign_id,
                                              const procedures::Campaign* campaign,
                                              const std::filesystem::path& dir,
                                              const std::filesystem::path& report_dir) {
  reports::CampaignReport report = reports::build_report(
      store, campaign_id,
      reports::ReportSources{campaign, dir, &bench.imu, bench.imu.heading_accuracy_deg,
                             alignment::Site{bench.latitude_rad, bench.height_m}});
  reports::write_report(report, report_dir);
  return report;
}

CampaignSession::CampaignSession(const SessionBench& bench, double time_scale)
    : bench_(bench), devices_(bench.config, time_scale) {}

procedures::CampaignRunner& CampaignSession::start(
    procedures::Store& store, procedures::Campaign campaign, const std::filesystem::path& dir,
    procedures::CampaignRunner::ProgressFn progress) {
  if (runner_) throw std::logic_error("CampaignSession::start: a session runs one campaign");
  dir_ = dir;
  runner_ = std::make_unique<procedures::CampaignRunner>(
      devices_.bench(), store, std::move(campaign), dir, std::move(progress));
  runner_->set_software_version(version_text());
  return *runner_;
}

reports::CampaignReport CampaignSession::write_report(
    const procedures::Store& store, const std::filesystem::path& report_dir) const {
  if (!runner_) throw std::logic_error("CampaignSession::write_report: no campaign started");
  return write_campaign_report(bench_.setup, store, runner_->campaign_id(), &runner_->campaign(),
                               dir_, report_dir);
}

}  // namespace bench
