#include "reports/exports.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

#include "devices/can/imu_log.hpp"
#include "devices/recording/sample_csv.hpp"

namespace reports {

std::vector<std::filesystem::path> write_trial_samples(const procedures::Store& store,
                                                       std::int64_t campaign_id,
                                                       const ReportSources& sources,
                                                       const std::filesystem::path& dir) {
  if (sources.dir.empty() || sources.imu == nullptr) {
    throw std::invalid_argument("write_trial_samples: needs the campaign's directory and IMU");
  }
  const std::filesystem::path out = dir / "samples";
  std::filesystem::create_directories(out);
  std::vector<std::filesystem::path> written;
  for (const procedures::TrialRecord& trial : store.trials(campaign_id)) {
    if (trial.recording.empty()) continue;
    const auto log = devices::can::read_imu_log(sources.dir / "recordings" / trial.recording,
                                                sources.imu->framing, sources.imu->rate_hz);
    char number[32];
    std::snprintf(number, sizeof number, "-%03zu.csv", trial.trial_index + 1);
    written.push_back(out / (trial.step_name + number));
    devices::recording::write_samples_csv(written.back(), log.samples);
  }
  return written;
}

}  // namespace reports
