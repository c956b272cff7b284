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
  row.slope_use = alignment->slope_use;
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

// The stored step that fitted `set` (procedures::step_source).
const procedures::StepRecord* fitting_step(const std::vector<procedures::StepRecord>& steps,
                                           const procedures::CoefficientSet& set) {
  const auto step = std::find_if(steps.begin(), steps.end(), [&](const auto& s) {
    return set.source == procedures::step_source(s.name);
  });
  return step == steps.end() ? nullptr : &*step;
}

// A slope set's calibration records and the fit of all of them near the set's constants: the
// records' own levels.
struct SlopeRecords {
  std::vector<alignment::WarmupRecord> records;
  alignment::WarmupFit fit;
};

std::optional<SlopeRecords> slope_records(
    const std::vector<procedures::CalibrationPoint>& points,
    const std::map<std::size_t, procedures::CalibrationRecordInfo>& info,
    const procedures::CoefficientSet& set) {
  if (!procedures::has_warmup_argument(set)) return std::nullopt;
  SlopeRecords s;
  s.records = procedures::warmup_records(points, info);
  s.fit = alignment::fit_warmup(s.records, set.thermal);
  if (s.fit.status != alignment::Status::ok) return std::nullopt;
  return s;
}

// The spread of the points of the step that fitted `set`: before and after the set (a slope
// set's points each less its record's level).
std::optional<CalibrationSpread> calibration_spread(
    const procedures::Store& store, std::int64_t campaign_id,
    const std::vector<procedures::StepRecord>& steps, const procedures::CoefficientSet& set) {
  const procedures::StepRecord* step = fitting_step(steps, set);
  if (step == nullptr || set.axes.size() != 3) return std::nullopt;
  const auto points = store.calibration_points(campaign_id, step->index);
  std::vector<Eigen::Vector3d> before;
  std::vector<Eigen::Vector3d> after;
  if (set.kind == procedures::CoefficientKind::slope) {
    const auto slope =
        slope_records(points, store.calibration_records(campaign_id, step->index), set);
    if (!slope) return std::nullopt;
    const alignment::WarmupCompensation w = procedures::warmup_compensation(set);
    for (std::size_t r = 0; r < slope->records.size(); ++r) {
      for (const auto& bin : slope->records[r].bins)
        before.push_back(bin.error - slope->fit.levels[r]);
      const auto res = alignment::warmup_residuals(w, slope->records[r], slope->fit.levels[r]);
      after.insert(after.end(), res.begin(), res.end());
    }
  } else {
    for (const auto& p : points) {
      if (p.samples == 0) continue;
      const Eigen::Vector3d b(p.bias[0], p.bias[1], p.bias[2]);
      Eigen::Vector3d model;
      for (const auto& axis : set.axes)
        model(static_cast<Eigen::Index>(axis.axis)) = axis.cubic(p.argument);
      before.push_back(b);
      after.push_back(b - model);
    }
  }
  if (before.empty()) return std::nullopt;
  CalibrationSpread spread;
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    const auto range = [axis](const std::vector<Eigen::Vector3d>& v) {
      const auto [lo, hi] = std::minmax_element(
          v.begin(), v.end(), [axis](const auto& a, const auto& b) { return a(axis) < b(axis); });
      return (*hi)(axis) - (*lo)(axis);
    };
    spread.before_mps2[axis] = range(before);
    spread.after_mps2[axis] = range(after);
  }
  spread.points = points.size();
  return spread;
}

// Groups of records by ambient: sorted, a new group wherever the next is more than 1 deg C on.
std::vector<std::vector<std::size_t>> ambient_groups(const std::vector<double>& ambient_c) {
  std::vector<std::size_t> order(ambient_c.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return ambient_c[a] < ambient_c[b]; });
  std::vector<std::vector<std::size_t>> groups;
  for (const std::size_t i : order) {
    if (groups.empty() || ambient_c[i] - ambient_c[groups.back().back()] > 1.0)
      groups.emplace_back();
    groups.back().push_back(i);
  }
  return groups;
}

// The pooled within-group scatter of vectors about their group's mean: the sum of squares and
// its degrees of freedom (n - groups).
std::pair<Eigen::Vector3d, std::size_t> within_group_scatter(const std::vector<Eigen::Vector3d>& v,
                                                             const std::vector<double>& ambient_c) {
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  std::size_t dof = 0;
  for (const auto& group : ambient_groups(ambient_c)) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const std::size_t i : group)
      mean += v[i];
    mean /= static_cast<double>(group.size());
    for (const std::size_t i : group)
      sq += (v[i] - mean).cwiseProduct(v[i] - mean);
    dof += group.size() - 1;
  }
  return {sq, dof};
}

// The largest z a held-out cold start may have: its two horizontal components over a scatter
// estimated on `dof` degrees of freedom make z^2 / 2 an F(2, dof) variable, whose survival is
// (1 + 2 f / dof)^(-dof / 2); the limit leaves cross_validation_false_fail over `starts`
// starts (Bonferroni).
double max_z(std::size_t dof, std::size_t starts) {
  const double nu = static_cast<double>(dof);
  const double p =
      cross_validation_false_fail / static_cast<double>(std::max<std::size_t>(starts, 1));
  return std::sqrt(2.0 * 0.5 * nu * (std::pow(p, -2.0 / nu) - 1.0));
}

// Leave-one-out check of the slope set a campaign fitted (docs/report-format.md): each record
// left out of the fit in turn, compensated by the fit of the others; a cold start judged
// against the turn-on scatter that its peers at the same ambient show.
std::optional<CrossValidation> cross_validation(const procedures::Store& store,
                                                std::int64_t campaign_id,
                                                const std::vector<procedures::StepRecord>& steps,
                                                const procedures::CoefficientSet& set,
                                                const ReportSources& sources) {
  const procedures::StepRecord* step = fitting_step(steps, set);
  if (set.kind != procedures::CoefficientKind::slope || step == nullptr || !sources.site) {
    return std::nullopt;
  }
  return cross_validate(store.calibration_points(campaign_id, step->index),
                        store.calibration_records(campaign_id, step->index), set,
                        alignment::Euler{step->position_deg[0] * alignment::deg,
                                         step->position_deg[1] * alignment::deg,
                                         step->position_deg[2] * alignment::deg},
                        *sources.site, sources.accuracy_deg);
}

}  // namespace

std::optional<CrossValidation> cross_validate(
    const std::vector<procedures::CalibrationPoint>& points,
    const std::map<std::size_t, procedures::CalibrationRecordInfo>& info,
    const procedures::CoefficientSet& set, const alignment::Euler& position,
    const alignment::Site& site, double accuracy_deg) {
  const auto slope = slope_records(points, info, set);
  if (!slope) return std::nullopt;
  const alignment::WarmupCompensation w = procedures::warmup_compensation(set);

  CrossValidation cv;
  const Eigen::Matrix3d c_bn = alignment::dcm_from_euler(position);
  // Eq. 14 of a body-axis ramp over the window at the calibration's position.
  const auto heading_of = [&](const Eigen::Vector3d& rate_n) {
    alignment::EquivalentErrors e;
    e.accel_bias_rate_n = rate_n;
    return alignment::heading_error_terms(e, site).north_ramp / alignment::deg;
  };
  const auto horizontal_n = [&](const Eigen::Vector3d& ramp_b) {
    return Eigen::Vector2d((c_bn * ramp_b).head<2>());
  };
  const auto worst = [&](double horizontal_ramp) {
    return std::abs(heading_of({0.0, horizontal_ramp / cv.window_s, 0.0}));
  };

  const std::vector<procedures::HeldOutRecord> held =
      procedures::leave_one_out(points, info, w, cv.window_s);
  // The turn-on scatter: the cold starts' raw ramps in the navigation frame about the mean of
  // their ambient, per horizontal component [m/s^2], on its degrees of freedom; `leave_out`: a
  // cold start not counted (the one judged).
  std::vector<Eigen::Vector3d> raw_n;
  std::vector<double> cold_ambient;
  for (const auto& h : held) {
    if (h.cold && h.fitted) {
      raw_n.push_back(c_bn * h.raw_ramp);
      cold_ambient.push_back(h.ambient_c);
    }
  }
  const auto scatter = [&](std::optional<std::size_t> leave_out) -> std::pair<double, std::size_t> {
    std::vector<Eigen::Vector3d> v;
    std::vector<double> a;
    for (std::size_t i = 0; i < raw_n.size(); ++i) {
      if (i == leave_out) continue;
      v.push_back(raw_n[i]);
      a.push_back(cold_ambient[i]);
    }
    const auto [sq, dof] = within_group_scatter(v, a);
    if (dof == 0) return {std::numeric_limits<double>::quiet_NaN(), 0};
    return {std::sqrt(sq.head<2>().sum() / (2.0 * static_cast<double>(dof))), dof};
  };
  const auto [sigma_all, dof_all] = scatter(std::nullopt);
  cv.scatter_dof = dof_all;
  cv.predicted_sigma_deg = std::isnan(sigma_all) ? sigma_all : worst(sigma_all);
  const std::size_t cold_count = raw_n.size();

  double sum_sq = 0.0;
  std::size_t cold_index = 0;
  for (const auto& h : held) {
    if (!h.fitted) continue;
    CrossValidationRow row;
    row.record = h.record;
    row.cold = h.cold;
    row.ambient_c = h.ambient_c;
    row.off_s = h.off_s;
    row.warmup_left = h.warmup_left;
    for (Eigen::Index axis = 0; axis < 3; ++axis)
      row.ramp_ug[axis] = to_ug(h.residual_ramp(axis));
    row.heading_deg = heading_of(c_bn * h.residual_ramp / cv.window_s);
    const Eigen::Vector2d e = horizontal_n(h.residual_ramp);
    row.worst_heading_deg = worst(e.norm());
    row.z = std::numeric_limits<double>::quiet_NaN();
    row.max_z = std::numeric_limits<double>::quiet_NaN();
    if (row.cold) {
      sum_sq += row.worst_heading_deg * row.worst_heading_deg;
      // Its residual is its own turn-on draw against the others' mean: the scatter of the
      // others, times sqrt(1 + 1 / (n - 1)), predicts it.
      const auto [sigma, dof] = scatter(cold_index);
      if (dof > 0) {
        const double inflation = std::sqrt(1.0 + 1.0 / static_cast<double>(cold_count - 1));
        row.z = e.norm() / (sigma * inflation);
        row.max_z = max_z(dof, cold_count);
        if (!(row.z <= row.max_z)) row.outcome = Outcome::fail;
      } else if (!(row.worst_heading_deg <= accuracy_deg)) {
        row.outcome = Outcome::fail;
      }
      if (row.outcome == Outcome::fail) cv.verdict = Outcome::fail;
      ++cold_index;
    }
    cv.rows.push_back(row);
  }
  if (cv.rows.empty()) return std::nullopt;
  cv.rms_worst_heading_deg =
      cold_count > 0 ? std::sqrt(sum_sq / static_cast<double>(cold_count)) : 0.0;
  if (!(cv.rms_worst_heading_deg <= accuracy_deg)) cv.verdict = Outcome::fail;

  // The records' levels about their ambient's mean: the turn-on biases.
  std::vector<double> ambient;
  for (const auto& r : slope->records)
    ambient.push_back(r.ambient_c);
  const auto [level_sq, level_dof] = within_group_scatter(slope->fit.levels, ambient);
  for (Eigen::Index axis = 0; axis < 3; ++axis) {
    cv.turn_on_sigma_ug[axis] =
        level_dof > 0 ? to_ug(std::sqrt(level_sq(axis) / static_cast<double>(level_dof)))
                      : std::numeric_limits<double>::quiet_NaN();
  }

  // The bins by warm-up left, each less its record's level: one cubic per axis and the paper's
  // shared shape through the same means.
  alignment::BiasBins by_left(alignment::CalibrationArgument::time_since_power_on,
                              {0.005, alignment::CalibrationBinning{}.min_samples});
  for (std::size_t r = 0; r < slope->records.size(); ++r) {
    const auto& record = slope->records[r];
    const double u0 = alignment::warmup_left(record.history, w.thermal).mid();
    for (const auto& bin : record.bins) {
      alignment::BiasBins::Bin b;
      b.count = static_cast<std::size_t>(bin.weight);
      b.argument_sum = w.left_after(u0, bin.t_s) * bin.weight;
      b.error_sum = (bin.error - slope->fit.levels[r]) * bin.weight;
      by_left.add_bin(b);
    }
  }
  std::vector<double> x;
  std::array<std::vector<double>, 3> y;
  by_left.means(x, y);
  const alignment::AxisFits per_axis = by_left.fit();
  const alignment::SharedShapeFit shared = alignment::fit_shared_shape(x, y);
  for (std::size_t axis = 0; axis < 3; ++axis) {
    if (per_axis.axes[axis].status == alignment::Status::ok)
      cv.per_axis_rms_ug[axis] = to_ug(per_axis.axes[axis].cubic.rms_residual);
  }
  if (shared.status == alignment::Status::ok) {
    cv.shared_fitted = true;
    for (std::size_t axis = 0; axis < 3; ++axis)
      cv.shared_rms_ug[axis] = to_ug(shared.rms_residual(static_cast<Eigen::Index>(axis)));
  }
  return cv;
}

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
