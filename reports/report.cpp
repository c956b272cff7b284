#include "reports/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <variant>

#include "alignment/attitude.hpp"
#include "alignment/error_theory.hpp"
#include "alignment/units.hpp"
#include "procedures/calibration.hpp"
#include "procedures/trial.hpp"
#include "reports/format.hpp"
#include "reports/recordings.hpp"

namespace reports {
namespace {

using procedures::CompensationSet;
using procedures::Outcome;

// ---------------------------------------------------------------------------------------------
// What the loaded campaign says about a step.

// A series' table name, start and compensation list, when the campaign file holds its step.
struct StepPlan {
  std::string table;
  std::optional<procedures::Start> start;  // an align step's start is whatever the IMU is in
  std::vector<CompensationSet> compensation;
};

// The plan of a step: as the run stored it (schema version 5), else from the campaign file the
// caller loaded, if any.
std::optional<StepPlan> find_plan(const procedures::StepRecord& stored,
                                  const procedures::Campaign* campaign) {
  if (!stored.table.empty()) return StepPlan{stored.table, stored.start, stored.compensation};
  const std::string& name = stored.name;
  if (campaign == nullptr) return std::nullopt;
  for (const auto& step : campaign->steps) {
    if (procedures::step_name(step) != name) continue;
    if (const auto* series = std::get_if<procedures::SeriesStep>(&step)) {
      // The loader may leave `table` empty for its default, the step's name.
      return StepPlan{series->table.empty() ? name : series->table, series->start,
                      series->compensation};
    }
    if (const auto* align = std::get_if<procedures::AlignStep>(&step)) {
      return StepPlan{name, std::nullopt, align->compensation};
    }
    return std::nullopt;
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// The series of one step.

const procedures::AlignmentRecord* find_alignment(const procedures::TrialRecord& trial,
                                                  CompensationSet set) {
  for (const auto& alignment : trial.alignments) {
    if (alignment.compensation == set) return &alignment;
  }
  return nullptr;
}

TrialRow make_row(const procedures::TrialRecord& trial, CompensationSet set) {
  TrialRow row;
  row.trial_index = trial.trial_index;
  row.position_deg = trial.position_deg[0];
  row.middle_deg = trial.position_deg[1];
  row.inner_deg = trial.position_deg[2];
  row.truth_heading_deg = trial.truth_heading_deg;
  const auto* alignment = find_alignment(trial, set);
  // An alignment the series asked for and did not get was not made: never a result.
  row.outcome = procedures::row_outcome(trial, set);
  if (alignment == nullptr) {
    row.heading_deg = row.error_deg = row.slope_indicator_deg = nan;
    return row;
  }
  row.heading_deg = alignment->heading_deg;
  row.error_deg = alignment->heading_error_deg;
  row.slope_indicator_deg = alignment->slope_indicator_deg;
  row.slope_indicator_sigma_deg = alignment->slope_indicator_sigma_deg;
  // Beyond 3 sigma of white noise, a compensated start's indicator says a ramp is left; a
  // store from before the sigma was kept has none to judge by.
  row.ramp_left = set != CompensationSet::none && row.slope_indicator_sigma_deg > 0.0 &&
                  std::abs(row.slope_indicator_deg) > 3.0 * row.slope_indicator_sigma_deg;
  row.note = alignment->note;
  return row;
}

// Appends the series of one series or align step, one per compensation set.
void append_step_series(std::vector<SeriesReport>& out, const procedures::StepRecord& step,
                        const std::vector<const procedures::TrialRecord*>& trials,
                        const std::optional<StepPlan>& plan) {
  std::vector<CompensationSet> sets;
  if (plan) sets = plan->compensation;
  for (const auto* trial : trials) {
    for (const auto& alignment : trial->alignments) {
      if (std::find(sets.begin(), sets.end(), alignment.compensation) == sets.end()) {
        sets.push_back(alignment.compensation);
      }
    }
  }
  // A trial that could not align at all still shows: under the series' sets, or under "none"
  // when nothing else names one.
  if (sets.empty() && !trials.empty()) sets.push_back(CompensationSet::none);

  procedures::Start start = procedures::Start::warm;
  if (plan && plan->start) {
    start = *plan->start;
  } else if (!trials.empty()) {
    start = trials.front()->start;
  }

  for (const auto set : sets) {
    SeriesReport series;
    series.name = step.name;
    series.table = plan ? plan->table : step.name;
    series.start = start;
    series.compensation = set;
    std::vector<double> pass_errors;
    for (const auto* trial : trials) {
      series.trials.push_back(make_row(*trial, set));
      if (series.trials.back().outcome == Outcome::pass) {
        pass_errors.push_back(series.trials.back().error_deg);
      }
    }
    series.statistics = error_statistics(pass_errors);
    // The run's verdict, stored with its step in the order of its compensation list.
    const auto stored = std::find(step.compensation.begin(), step.compensation.end(), set);
    if (stored != step.compensation.end() && step.verdicts.size() == step.compensation.size()) {
      series.stored_verdict =
          step.verdicts[static_cast<std::size_t>(stored - step.compensation.begin())];
    }
    out.push_back(std::move(series));
  }
}

// ---------------------------------------------------------------------------------------------
// Calibration spreads and the slope calibration's cross-validation.

// The spread of the points of the step that fitted `set` (procedures::step_source).
std::optional<CalibrationSpread> calibration_spread(
    const procedures::Store& store, std::int64_t campaign_id,
    const std::vector<procedures::StepRecord>& steps, const procedures::CoefficientSet& set) {
  const auto step = std::find_if(steps.begin(), steps.end(), [&](const auto& s) {
    return set.source == procedures::step_source(s.name);
  });
  if (step == steps.end() || set.axes.size() != 3) return std::nullopt;
  const auto points = store.calibration_points(campaign_id, step->index);
  CalibrationSpread spread;
  for (const auto& axis : set.axes) {
    double before_min = std::numeric_limits<double>::infinity();
    double before_max = -before_min;
    double after_min = before_min;
    double after_max = -before_min;
    for (const auto& p : points) {
      if (p.samples == 0 || axis.axis >= 3) continue;
      const double before = p.bias[axis.axis];
      const double after = before - axis.cubic(p.argument_c);
      before_min = std::min(before_min, before);
      before_max = std::max(before_max, before);
      after_min = std::min(after_min, after);
      after_max = std::max(after_max, after);
    }
    if (before_min > before_max) return std::nullopt;
    spread.before_mps2[axis.axis] = before_max - before_min;
    spread.after_mps2[axis.axis] = after_max - after_min;
  }
  spread.points = points.size();
  return spread;
}

// The slope calibration step that fitted `set`: as the run stored it (schema version 5), else
// from the campaign file the caller loaded, if it holds it.
std::optional<procedures::SlopeCalibrationStep> slope_step(
    const std::vector<procedures::StepRecord>& steps, const procedures::Campaign* campaign,
    const procedures::CoefficientSet& set) {
  for (const auto& s : steps) {
    if (s.kind != "calibrate-slope" || set.source != procedures::step_source(s.name) ||
        s.temperatures_c.empty()) {
      continue;
    }
    procedures::SlopeCalibrationStep step;
    step.name = s.name;
    step.position = {s.position_deg[0] * alignment::deg, s.position_deg[1] * alignment::deg,
                     s.position_deg[2] * alignment::deg};
    step.temperatures_c = s.temperatures_c;
    step.starts_per_temperature = s.starts_per_temperature;
    step.record_s = s.record_s;
    return step;
  }
  if (campaign == nullptr) return std::nullopt;
  for (const auto& step : campaign->steps) {
    const auto* slope = std::get_if<procedures::SlopeCalibrationStep>(&step);
    if (slope != nullptr && set.source == procedures::step_source(slope->name)) return *slope;
  }
  return std::nullopt;
}

// The weighted least-squares slope of y against t.
double weighted_slope(const std::vector<double>& t, const std::vector<double>& y,
                      const std::vector<double>& w) {
  double sw = 0.0;
  double st = 0.0;
  double sy = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    sw += w[i];
    st += w[i] * t[i];
    sy += w[i] * y[i];
  }
  const double mt = st / sw;
  const double my = sy / sw;
  double stt = 0.0;
  double sty = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    stt += w[i] * (t[i] - mt) * (t[i] - mt);
    sty += w[i] * (t[i] - mt) * (y[i] - my);
  }
  return stt > 0.0 ? sty / stt : nan;
}

// Leave-one-out check of the slope set a campaign fitted (docs/report-format.md): each cold start
// left out of the fit in turn, compensated by the fit of the others, and its residual ramp over
// the first window_s. A record's bins are in the order of its rise above the air, which a cold
// start climbs monotonically; their sample counts give each bin's time since power-on over the
// step's record_s.
std::optional<CrossValidation> cross_validation(const procedures::Store& store,
                                                std::int64_t campaign_id,
                                                const std::vector<procedures::StepRecord>& steps,
                                                const procedures::CoefficientSet& set,
                                                const ReportSources& sources) {
  const std::optional<procedures::SlopeCalibrationStep> step =
      slope_step(steps, sources.campaign, set);
  if (set.kind != procedures::CoefficientKind::slope || !step || !sources.site) {
    return std::nullopt;
  }
  const auto stored =
      std::find_if(steps.begin(), steps.end(), [&](const auto& s) { return s.name == step->name; });
  if (stored == steps.end()) return std::nullopt;
  const auto points = store.calibration_points(campaign_id, stored->index);
  std::map<std::size_t, std::vector<procedures::CalibrationPoint>> by_record;
  for (const auto& p : points)
    by_record[p.record].push_back(p);

  CrossValidation cv;
  const Eigen::Matrix3d c_bn = alignment::dcm_from_euler(
      {step->position.outer_rad, step->position.middle_rad, step->position.inner_rad});
  const auto heading_of = [&](const Eigen::Vector3d& rate_n) {
    alignment::EquivalentErrors e;
    e.accel_bias_rate_n = rate_n;
    return alignment::heading_error_terms(e, *sources.site).north_ramp / alignment::deg;
  };
  for (auto& [record, own] : by_record) {
    const alignment::AxisFits fits = procedures::slope_bins(points, record).fit();
    if (fits.status != alignment::Status::ok) continue;
    std::sort(own.begin(), own.end(),
              [](const auto& a, const auto& b) { return a.argument_c < b.argument_c; });
    double total = 0.0;
    for (const auto& p : own)
      total += static_cast<double>(p.samples);
    std::vector<double> t;
    std::vector<double> w;
    std::array<std::vector<double>, 3> residual;
    double before = 0.0;
    for (const auto& p : own) {
      const double mid = (before + 0.5 * static_cast<double>(p.samples)) / total * step->record_s;
      before += static_cast<double>(p.samples);
      if (mid > cv.window_s) break;
      t.push_back(mid);
      w.push_back(static_cast<double>(p.samples));
      for (std::size_t axis = 0; axis < 3; ++axis)
        residual[axis].push_back(p.bias[axis] - fits.axes[axis].cubic(p.argument_c));
    }
    if (t.size() < 2) continue;
    CrossValidationRow row;
    row.record = record;
    row.air_c = step->temperatures_c[std::min(record / step->starts_per_temperature,
                                              step->temperatures_c.size() - 1)];
    Eigen::Vector3d rate_b;
    for (std::size_t axis = 0; axis < 3; ++axis) {
      rate_b(static_cast<Eigen::Index>(axis)) = weighted_slope(t, residual[axis], w);
      row.ramp_ug[axis] = to_ug(rate_b(static_cast<Eigen::Index>(axis)) * cv.window_s);
    }
    const Eigen::Vector3d rate_n = c_bn * rate_b;
    row.heading_deg = heading_of(rate_n);
    row.worst_heading_deg = heading_of({0.0, rate_n.head<2>().norm(), 0.0});
    if (!(std::abs(row.worst_heading_deg) <= sources.accuracy_deg)) {
      cv.verdict = procedures::Outcome::fail;
    }
    cv.rows.push_back(row);
  }
  if (cv.rows.empty()) return std::nullopt;
  for (const auto& axis : set.axes) {
    if (axis.axis < 3) cv.per_axis_rms_ug[axis.axis] = to_ug(axis.cubic.rms_residual);
  }
  const alignment::SharedShapeFit shared = procedures::slope_bins(points).fit_shared_shape();
  if (shared.status == alignment::Status::ok) {
    cv.shared_fitted = true;
    for (std::size_t axis = 0; axis < 3; ++axis)
      cv.shared_rms_ug[axis] = to_ug(shared.rms_residual(static_cast<Eigen::Index>(axis)));
  }
  return cv;
}

}  // namespace

std::vector<SeriesReport> build_series(const std::vector<procedures::StepRecord>& steps,
                                       const std::vector<procedures::TrialRecord>& trials,
                                       const procedures::Campaign* campaign) {
  std::vector<SeriesReport> series;
  for (const auto& step : steps) {
    if (step.kind != "series" && step.kind != "align") continue;
    std::vector<const procedures::TrialRecord*> step_trials;
    for (const auto& trial : trials) {
      if (trial.step_index == step.index) step_trials.push_back(&trial);
    }
    append_step_series(series, step, step_trials, find_plan(step, campaign));
  }
  return series;
}

CampaignReport build_report(const procedures::Store& store, std::int64_t campaign_id,
                            const ReportSources& sources) {
  auto record = store.campaign(campaign_id);
  if (!record) {
    throw std::runtime_error("build_report: no campaign " + std::to_string(campaign_id) +
                             " in the store");
  }
  CampaignReport report;
  report.campaign = std::move(*record);
  const procedures::CampaignRecord& c = report.campaign;
  // What the run stored of its bench (schema version 5) is what the report uses; a campaign of
  // an older store takes it from `sources` (the bench config at report time), and says so.
  ReportSources resolved = sources;
  const std::optional<procedures::ImuSetup> imu = stored_imu(c);
  if (imu) {
    resolved.imu = &*imu;
  } else {
    report.missing.push_back(sources.imu != nullptr
                                 ? "the IMU's framing and rate: taken from the bench config now"
                                 : "the IMU's framing and rate: no cold-start traces");
  }
  if (!std::isnan(c.latitude_deg)) {
    resolved.site = alignment::Site{c.latitude_deg * alignment::deg, c.height_m};
  } else {
    report.missing.push_back(sources.site ? "the site: taken from the bench config now"
                                          : "the site: no cross-validation");
  }
  if (!std::isnan(c.accuracy_deg)) {
    resolved.accuracy_deg = c.accuracy_deg;
  } else {
    char limit[64];
    std::snprintf(limit, sizeof limit, "%.3f", sources.accuracy_deg);
    report.missing.push_back(std::string("the heading accuracy the series were judged against: ±") +
                             limit + " deg used");
  }
  report.accuracy_deg = resolved.accuracy_deg;

  const auto trials = store.trials(campaign_id);
  const auto steps = store.steps(campaign_id);
  for (const auto& step : steps)
    report.step_names.push_back(step.name);
  report.series = build_series(steps, trials, sources.campaign);
  report.calibrations = store.campaign_coefficients(campaign_id);
  for (const auto& set : report.calibrations) {
    report.spreads.push_back(calibration_spread(store, campaign_id, steps, set));
    report.cross_validations.push_back(cross_validation(store, campaign_id, steps, set, resolved));
  }
  report.events = store.events(campaign_id);
  report.monitor = store.monitor(campaign_id);
  if (std::any_of(steps.begin(), steps.end(), [](const auto& s) {
        return (s.kind == "series" || s.kind == "align") && s.table.empty();
      })) {
    report.missing.push_back(sources.campaign != nullptr
                                 ? "the series' tables, starts and compensation lists: taken "
                                   "from the campaign file now"
                                 : "the series' tables, starts and compensation lists: a "
                                   "series' table is its step's name");
  }
  if (!resolved.dir.empty() && resolved.imu != nullptr) {
    // Each trace is compensated with the sets its alignment recorded; an alignment of an older
    // store recorded none, and gets the IMU's latest (said).
    const alignment::ImuCompensation latest =
        procedures::latest_compensation(store, report.campaign.imu_serial);
    bool used_latest = false;
    const auto compensation_of = [&](const procedures::TrialRecord& trial, CompensationSet set) {
      const procedures::AlignmentRecord* a = find_alignment(trial, set);
      if (a == nullptr || set == CompensationSet::none ||
          (a->temperature_set_id == 0 && a->slope_set_id == 0 && a->accel_triad_set_id == 0 &&
           a->gyro_triad_set_id == 0)) {
        used_latest = used_latest || set != CompensationSet::none;
        return procedures::coefficients_of(set, latest);
      }
      const auto by_id = [&](std::int64_t id) {
        return id == 0 ? std::nullopt : store.coefficient_set(id);
      };
      return procedures::coefficients_of(
          set,
          procedures::to_compensation(by_id(a->temperature_set_id), by_id(a->slope_set_id),
                                      by_id(a->accel_triad_set_id), by_id(a->gyro_triad_set_id)));
    };
    std::vector<std::string> absent;
    report.cold_starts =
        cold_start_traces(report.series, trials, resolved, compensation_of, absent);
    if (resolved.site) {
      report.static_records =
          static_record_reports(steps, campaign_id, resolved.dir, *resolved.imu, *resolved.site,
                                sources.campaign, report.missing);
      report.repeatability = repeatability_reports(steps, trials, resolved.dir, *resolved.imu,
                                                   *resolved.site, report.missing);
    }
    if (!absent.empty()) {
      report.missing.push_back("the recordings of " + std::to_string(absent.size()) +
                               " cold starts (first: " + absent.front() +
                               "): no cold-start traces of them");
    }
    if (used_latest) {
      report.missing.push_back(
          "the coefficient sets of the alignments: traces compensated with the IMU's latest");
    }
  }
  return report;
}

std::optional<procedures::ImuSetup> stored_imu(const procedures::CampaignRecord& campaign) {
  if (!campaign.framed) return std::nullopt;
  procedures::ImuSetup imu;
  imu.serial = campaign.imu_serial;
  imu.rate_hz = campaign.imu_rate_hz;
  imu.framing.base_id = static_cast<decltype(imu.framing.base_id)>(campaign.imu_base_id);
  imu.framing.extended = campaign.imu_extended;
  imu.framing.fd = campaign.imu_fd;
  imu.heading_accuracy_deg = campaign.accuracy_deg;
  return imu;
}

procedures::Outcome verdict_of(const SeriesReport& series, double accuracy_deg) {
  return series.stored_verdict ? *series.stored_verdict
                               : series_verdict(series.statistics, accuracy_deg);
}

}  // namespace reports
