#include "reports/realign.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <optional>
#include <span>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <variant>

#include "alignment/units.hpp"
#include "devices/atomic_file.hpp"
#include "devices/input_error.hpp"
#include "procedures/trial.hpp"
#include "reports/format.hpp"
#include "reports/recordings.hpp"
#include "reports/report_md.hpp"

namespace reports {
namespace {

using procedures::Outcome;

// The window and coarse time a step aligned with: its settings in the campaign file.
const procedures::AlignSettings& align_settings(const procedures::Campaign& campaign,
                                                const std::string& step_name) {
  for (const auto& step : campaign.steps) {
    if (procedures::step_name(step) != step_name) continue;
    if (const auto* series = std::get_if<procedures::SeriesStep>(&step)) return series->align;
    if (const auto* align = std::get_if<procedures::AlignStep>(&step)) return align->align;
  }
  throw std::runtime_error("realign: the campaign file has no series or align step '" + step_name +
                           "' of the stored trials");
}

// Of each kind, the file's last set for the IMU.
struct GivenSets {
  std::optional<procedures::CoefficientSet> temperature;
  std::optional<procedures::CoefficientSet> slope;
  std::optional<procedures::CoefficientSet> accel_triad;
  std::optional<procedures::CoefficientSet> gyro_triad;

  std::optional<procedures::CoefficientSet>& of(procedures::CoefficientKind kind) {
    switch (kind) {
      case procedures::CoefficientKind::temperature:
        return temperature;
      case procedures::CoefficientKind::slope:
        return slope;
      case procedures::CoefficientKind::accelerometer_triad:
        return accel_triad;
      case procedures::CoefficientKind::gyro_triad:
        break;
    }
    return gyro_triad;
  }
};

GivenSets given_sets(const std::vector<procedures::CoefficientSet>& sets,
                     const std::string& imu_serial, const std::filesystem::path& file) {
  GivenSets given;
  for (const auto& set : sets) {
    if (set.imu_serial != imu_serial) continue;
    given.of(set.kind) = set;
  }
  if (!given.temperature && !given.slope && !given.accel_triad && !given.gyro_triad) {
    throw devices::InputError(
        file.string(), "",
        "holds no coefficient set of IMU " + imu_serial + " (the campaign's IMU)");
  }
  return given;
}

// The trial aligned again from its recording with `coefficients`, or nothing for a trial that
// was not aligned (a data fault voids its window; it failed before it could align).
std::optional<procedures::TrialRecord> realign_trial(const procedures::TrialRecord& trial,
                                                     const ReportSources& sources,
                                                     const alignment::ImuCompensation& coefficients,
                                                     bool was_inside) {
  if (trial.outcome == Outcome::error || trial.outcome == Outcome::aborted ||
      trial.alignments.empty() || trial.recording.empty()) {
    return std::nullopt;
  }
  const std::filesystem::path file = sources.dir / "recordings" / trial.recording;
  if (!std::filesystem::exists(file)) {
    throw devices::InputError(file.string(), "",
                              "does not exist: the recording of trial " +
                                  std::to_string(trial.trial_index + 1) + " of step " +
                                  trial.step_name);
  }
  const std::vector<alignment::ImuSample> samples = trial_samples(sources, trial);
  if (samples.size() < trial.samples) {
    throw devices::InputError(file.string(), "",
                              "holds " + std::to_string(samples.size()) +
                                  " samples, fewer than the " + std::to_string(trial.samples) +
                                  " its trial aligned");
  }
  // The recording starts with the window: the runner aligned its first `samples`.
  const std::span<const alignment::ImuSample> window(samples.data(), trial.samples);
  std::vector<procedures::CompensationSet> sets;
  for (const auto& alignment : trial.alignments)
    sets.push_back(alignment.compensation);
  procedures::TrialRecord out = trial;
  out.alignments = procedures::align_window(window, *sources.site,
                                            align_settings(*sources.campaign, trial.step_name),
                                            sets, coefficients, trial, was_inside);
  return out;
}

// ---------------------------------------------------------------------------------------------
// report.md and report.csv

// Whether a row's numbers are a result: an ERROR or ABORTED row's are not, whatever its
// alignment holds (a data fault voids the window; an alignment that failed has no heading), so
// they are never shown nor compared.
bool is_result(const TrialRow& row) {
  return row.outcome == Outcome::pass || row.outcome == Outcome::fail;
}

// A row's heading cell: the heading, with its outcome when it is not PASS; the outcome alone
// when the row is no result.
std::string heading_cell(const TrialRow& row) {
  return is_result(row) ? md_heading_cell(row) : procedures::to_string(row.outcome);
}

// A number of a row for report.md (3 decimals) or report.csv (exact), empty when it is no
// result.
std::string md_number(const TrialRow& row, double value) {
  return is_result(row) ? fixed3(value) : std::string();
}
std::string csv_number(const TrialRow& row, double value) {
  return is_result(row) ? exact(value) : std::string();
}

std::string statistics_cell(const SeriesReport& series, double accuracy_deg) {
  if (series.statistics.n == 0) return "no PASS trial";
  return md_statistics_cell(series, accuracy_deg) + " (n " + std::to_string(series.statistics.n) +
         ")";
}

std::string markdown(const RealignReport& report) {
  const auto& campaign = report.campaign;
  std::string md = "# Re-alignment: " + md_cell(campaign.name) + "\n\n";
  md += "- Campaign id: " + std::to_string(campaign.id) + " (IMU " + md_cell(campaign.imu_serial) +
        ", file " + md_cell(campaign.file) + ")\n";
  md += "- Software version of the run: " +
        md_cell(software_version_text(campaign.software_version)) + "\n";
  md += "- Coefficients: " + md_cell(report.coefficients_file) + ":";
  for (std::size_t i = 0; i < report.sets.size(); ++i) {
    md += std::string(i == 0 ? " " : ", ") + procedures::to_string(report.sets[i].kind) +
          " (source: " + md_cell(report.sets[i].source) + ")";
  }
  md += "\n- Trials re-aligned from their recordings: " + std::to_string(report.trials_realigned) +
        "; the others (ERROR or ABORTED) keep their stored rows.\n\n";
  md +=
      "Stored: the alignments the store holds, made with the coefficients the campaign ran "
      "with. Re-aligned: the same recordings aligned again the same way with the coefficients "
      "above. Nothing stored was changed.\n\n";

  md +=
      "## Series\n\nMean error ± precision (1σ), deg, over PASS trials, and the verdict "
      "against ±" +
      fixed3(report.accuracy_deg) + " deg.\n\n";
  md +=
      "| Series | Table | Start | Compensation | Stored | Re-aligned | Re-aligned − stored mean "
      "(deg) |\n|---|---|---|---|---:|---:|---:|\n";
  for (std::size_t i = 0; i < report.stored.size(); ++i) {
    const SeriesReport& s = report.stored[i];
    const SeriesReport& r = report.realigned[i];
    std::string line = "|";
    append_cell(line, s.name);
    append_cell(line, s.table);
    append_cell(line, procedures::to_string(s.start));
    append_cell(line, procedures::to_string(s.compensation));
    append_cell(line, statistics_cell(s, report.accuracy_deg));
    append_cell(line, statistics_cell(r, report.accuracy_deg));
    const bool both = s.statistics.n > 0 && r.statistics.n > 0;
    append_cell(line, both ? fixed3(r.statistics.mean_deg - s.statistics.mean_deg) : "");
    md += line + "\n";
  }

  md += "\n## Trials\n\nHeadings and errors in deg.\n\n";
  for (std::size_t i = 0; i < report.stored.size(); ++i) {
    const SeriesReport& s = report.stored[i];
    const SeriesReport& r = report.realigned[i];
    md += "### " + md_cell(s.name) + ", compensation " + procedures::to_string(s.compensation) +
          "\n\n";
    md +=
        "| Trial | Position (deg) | Truth (deg) | Stored heading | Re-aligned heading | Stored "
        "error | Re-aligned error | Re-aligned − stored |\n"
        "|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (std::size_t t = 0; t < s.trials.size(); ++t) {
      const TrialRow& a = s.trials[t];
      const TrialRow& b = r.trials[t];
      std::string line = "|";
      append_cell(line, std::to_string(a.trial_index + 1));
      append_cell(line, fixed3(a.position_deg));
      append_cell(line, fixed3(a.truth_heading_deg));
      append_cell(line, heading_cell(a));
      append_cell(line, heading_cell(b));
      append_cell(line, md_number(a, a.error_deg));
      append_cell(line, md_number(b, b.error_deg));
      append_cell(line, is_result(a) && is_result(b) ? fixed3(b.error_deg - a.error_deg) : "");
      md += line + "\n";
    }
    md += "\n";
  }
  return md;
}

std::string csv(const RealignReport& report) {
  std::string text =
      "campaign_id,series,table,start,compensation,trial,position_deg,truth_heading_deg,"
      "stored_heading_deg,stored_error_deg,stored_outcome,heading_deg,error_deg,"
      "slope_indicator_deg,outcome,slope_use\n";
  const std::string id = std::to_string(report.campaign.id);
  for (std::size_t i = 0; i < report.stored.size(); ++i) {
    const SeriesReport& s = report.stored[i];
    const std::string lead = id + "," + csv_field(s.name) + "," + csv_field(s.table) + "," +
                             procedures::to_string(s.start) + "," +
                             procedures::to_string(s.compensation) + ",";
    for (std::size_t t = 0; t < s.trials.size(); ++t) {
      const TrialRow& a = s.trials[t];
      const TrialRow& b = report.realigned[i].trials[t];
      text += lead + std::to_string(a.trial_index) + "," + exact(a.position_deg) + "," +
              exact(a.truth_heading_deg) + "," + csv_number(a, a.heading_deg) + "," +
              csv_number(a, a.error_deg) + "," + procedures::to_string(a.outcome) + "," +
              csv_number(b, b.heading_deg) + "," + csv_number(b, b.error_deg) + "," +
              csv_number(b, b.slope_indicator_deg) + "," + procedures::to_string(b.outcome) + "," +
              procedures::to_string(b.slope_use) + "\n";
    }
  }
  return text;
}

}  // namespace

RealignReport realign_campaign(const procedures::Store& store, std::int64_t campaign_id,
                               const ReportSources& sources,
                               const std::filesystem::path& coefficients_file,
                               const std::vector<procedures::CoefficientSet>& sets) {
  if (sources.dir.empty() || sources.imu == nullptr || !sources.site ||
      sources.campaign == nullptr) {
    throw std::invalid_argument(
        "realign_campaign: needs the campaign's directory, IMU, site and campaign file");
  }
  auto record = store.campaign(campaign_id);
  if (!record) {
    throw std::runtime_error("realign_campaign: no campaign " + std::to_string(campaign_id) +
                             " in the store");
  }
  RealignReport report;
  report.campaign = std::move(*record);
  report.coefficients_file = coefficients_file.string();
  report.accuracy_deg = sources.accuracy_deg;
  const GivenSets given = given_sets(sets, report.campaign.imu_serial, coefficients_file);
  for (const auto* set :
       {&given.accel_triad, &given.gyro_triad, &given.temperature, &given.slope}) {
    if (*set) report.sets.push_back(**set);
  }
  const alignment::ImuCompensation coefficients = procedures::to_compensation(
      given.temperature, given.slope, given.accel_triad, given.gyro_triad);

  const auto steps = store.steps(campaign_id);
  const auto trials = store.trials(campaign_id);
  // Eq. 16's hysteresis runs along each step's trials, in order, from what is stored of them.
  std::vector<char> was_inside(trials.size(), 1);
  for (std::size_t i = 1; i < trials.size(); ++i) {
    if (trials[i].step_index != trials[i - 1].step_index) continue;  // a step starts inside
    was_inside[i] =
        procedures::slope_inside_after(trials[i - 1], coefficients, was_inside[i - 1] != 0);
  }
  // Trials are independent (decode a file, align copies of it), and half the time is decoding
  // the recordings' text: one worker per core, each taking the next trial. Results and errors
  // are kept by trial, so the output and the error reported are those of the serial order.
  std::vector<std::optional<procedures::TrialRecord>> again(trials.size());
  std::vector<std::exception_ptr> errors(trials.size());
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < trials.size(); i = next++) {
      try {
        again[i] = realign_trial(trials[i], sources, coefficients, was_inside[i] != 0);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  {
    const std::size_t workers = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1,
                                                        std::max<std::size_t>(trials.size(), 1));
    std::vector<std::jthread> pool;
    for (std::size_t w = 1; w < workers; ++w)
      pool.emplace_back(work);
    work();
  }  // the jthreads join here
  std::vector<procedures::TrialRecord> realigned;
  realigned.reserve(trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (errors[i]) std::rethrow_exception(errors[i]);
    report.trials_realigned += again[i] ? 1 : 0;
    if (again[i]) {
      realigned.push_back(std::move(*again[i]));
    } else {
      realigned.push_back(trials[i]);
    }
  }
  report.stored = build_series(steps, trials, sources.campaign);
  report.realigned = build_series(steps, realigned, sources.campaign);
  // The verdicts stored with the steps are the stored alignments': the re-aligned series are
  // judged again, against the same accuracy.
  for (SeriesReport& series : report.realigned)
    series.stored_verdict.reset();
  return report;
}

std::vector<std::filesystem::path> write_realign_report(const RealignReport& report,
                                                        const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw std::system_error(
        ec.value(), std::generic_category(),
        "write_realign_report: cannot create the directory '" + dir.string() + "'");
  }
  std::vector<std::filesystem::path> written{dir / "report.md", dir / "report.csv"};
  devices::write_file_atomically(written[0], markdown(report), "write_realign_report");
  devices::write_file_atomically(written[1], csv(report), "write_realign_report");
  return written;
}

}  // namespace reports
