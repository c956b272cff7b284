#include "reports/recordings.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>

#include "devices/can/imu_log.hpp"
#include "procedures/trial.hpp"

namespace reports {
namespace {

using procedures::Outcome;

// One-second means of the specific force less the first second's mean, per axis.
void one_second_means(std::span<const alignment::ImuSample> samples, double rate_hz,
                      std::vector<double>* time_s, std::vector<double> (&out)[3]) {
  const auto per_second = static_cast<std::size_t>(std::lround(rate_hz));
  if (per_second == 0) return;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (std::size_t start = 0; start + per_second <= samples.size(); start += per_second) {
    Eigen::Vector3d dv = Eigen::Vector3d::Zero();
    for (std::size_t i = start; i < start + per_second; ++i)
      dv += samples[i].dv;
    // per_second samples span one second: their summed increment is the mean force.
    if (start == 0) first = dv;
    if (time_s != nullptr) time_s->push_back(static_cast<double>(start) / rate_hz);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      const auto a = static_cast<Eigen::Index>(axis);
      out[axis].push_back(dv[a] - first[a]);
    }
  }
}

}  // namespace

std::vector<ColdStartTrace> cold_start_traces(const std::vector<SeriesReport>& series,
                                              const std::vector<procedures::TrialRecord>& trials,
                                              const ReportSources& sources,
                                              const TrialCompensation& compensation_of,
                                              std::vector<std::string>& absent) {
  std::vector<ColdStartTrace> traces;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const SeriesReport& s = series[i];
    // A step's series come together, one per set: its last set is the most compensated.
    const bool last_of_step = i + 1 == series.size() || series[i + 1].name != s.name;
    if (s.start != procedures::Start::cold || !last_of_step) continue;
    for (const TrialRow& row : s.trials) {
      if (row.outcome != Outcome::pass) continue;
      const auto trial = std::find_if(trials.begin(), trials.end(), [&](const auto& t) {
        return t.step_name == s.name && t.trial_index == row.trial_index;
      });
      if (trial == trials.end() || trial->recording.empty()) continue;
      if (!std::filesystem::exists(sources.dir / "recordings" / trial->recording)) {
        absent.push_back(trial->recording);
        continue;
      }
      std::vector<alignment::ImuSample> samples = trial_samples(sources, *trial);
      ColdStartTrace trace;
      trace.series = s.name;
      trace.trial_index = row.trial_index;
      trace.compensation = s.compensation;
      one_second_means(samples, sources.imu->rate_hz, &trace.time_s, trace.raw_mps2);
      // Eq. 16 as the trial's alignment applied it.
      const alignment::ImuCompensation with = compensation_of(*trial, s.compensation);
      const auto aligned =
          std::find_if(trial->alignments.begin(), trial->alignments.end(),
                       [&](const auto& a) { return a.compensation == s.compensation; });
      std::optional<alignment::WarmupArgument> argument;
      if (with.slope && aligned != trial->alignments.end() &&
          aligned->slope_use == alignment::SlopeUse::applied) {
        argument = procedures::warmup_argument(*trial, *with.slope);
      }
      alignment::compensate(samples, with, argument);
      one_second_means(samples, sources.imu->rate_hz, nullptr, trace.compensated_mps2);
      traces.push_back(std::move(trace));
    }
  }
  return traces;
}

std::vector<alignment::ImuSample> trial_samples(const ReportSources& sources,
                                                const procedures::TrialRecord& trial) {
  if (sources.dir.empty() || sources.imu == nullptr) {
    throw std::invalid_argument("trial_samples: needs the campaign's directory and IMU");
  }
  return devices::can::read_imu_log(sources.dir / "recordings" / trial.recording,
                                    sources.imu->framing, sources.imu->rate_hz)
      .samples;
}

}  // namespace reports
