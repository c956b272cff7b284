#include "reports/exports.hpp"

#include <cstdio>
#include <string>

#include "devices/recording/sample_csv.hpp"
#include "reports/recordings.hpp"

namespace reports {

std::vector<std::filesystem::path> write_trial_samples(const procedures::Store& store,
                                                       std::int64_t campaign_id,
                                                       const ReportSources& sources,
                                                       const std::filesystem::path& dir) {
  const std::filesystem::path out = dir / "samples";
  std::filesystem::create_directories(out);
  std::vector<std::filesystem::path> written;
  for (const procedures::TrialRecord& trial : store.trials(campaign_id)) {
    if (trial.recording.empty()) continue;
    const std::vector<alignment::ImuSample> samples = trial_samples(sources, trial);
    char number[32];
    std::snprintf(number, sizeof number, "-%03zu.csv", trial.trial_index + 1);
    written.push_back(out / (trial.step_name + number));
    devices::recording::write_samples_csv(written.back(), samples);
  }
  return written;
}

}  // namespace reports
