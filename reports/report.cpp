#include "reports/report.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <variant>

#include <nlohmann/json.hpp>

#include "alignment/attitude.hpp"
#include "alignment/error_theory.hpp"
#include "alignment/units.hpp"
#include "devices/atomic_file.hpp"
#include "devices/can/imu_log.hpp"
#include "devices/text.hpp"
#include "procedures/calibration.hpp"
#include "procedures/trial.hpp"
#include "reports/figures.hpp"

namespace reports {
namespace {

using procedures::CompensationSet;
using procedures::Outcome;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// What the loaded campaign says about a step.

// A series' table name, start and compensation list, when the campaign file holds its step.
struct StepPlan {
  std::string table;
  std::optional<procedures::Start> start;  // an align step's start is whatever the IMU is in
  std::vector<CompensationSet> compensation;
};

std::optional<StepPlan> find_plan(const procedures::Campaign* campaign, const std::string& name) {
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
  const bool trial_void = trial.outcome == Outcome::error || trial.outcome == Outcome::aborted;
  if (alignment == nullptr) {
    row.heading_deg = row.error_deg = row.slope_indicator_deg = nan;
    // An alignment the series asked for and did not get was not made: never a result.
    row.outcome = trial_void ? trial.outcome : Outcome::error;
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
  row.outcome = trial_void ? trial.outcome : alignment->outcome;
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
    out.push_back(std::move(series));
  }
}

// ---------------------------------------------------------------------------------------------
// Calibration spreads and cold-start traces.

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

// Bias [m/s^2 per deg C^i] in micro-g per deg C^i, the unit of accelerometer specifications.
double to_ug(double bias_mps2) {
  return bias_mps2 / (1e-6 * alignment::g0);
}

// The slope calibration step of the loaded campaign that fitted `set`, if it holds it.
const procedures::SlopeCalibrationStep* slope_step(const procedures::Campaign* campaign,
                                                   const procedures::CoefficientSet& set) {
  if (campaign == nullptr) return nullptr;
  for (const auto& step : campaign->steps) {
    const auto* slope = std::get_if<procedures::SlopeCalibrationStep>(&step);
    if (slope != nullptr && set.source == procedures::step_source(slope->name)) return slope;
  }
  return nullptr;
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
  const procedures::SlopeCalibrationStep* step = slope_step(sources.campaign, set);
  if (set.kind != procedures::CoefficientKind::slope || step == nullptr || !sources.site) {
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

std::vector<ColdStartTrace> cold_start_traces(const std::vector<SeriesReport>& series,
                                              const std::vector<procedures::TrialRecord>& trials,
                                              const ReportSources& sources,
                                              const alignment::AccelCompensation& stored) {
  std::vector<ColdStartTrace> traces;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const SeriesReport& s = series[i];
    // A step's series come together, one per set: its last set is the most compensated.
    const bool last_of_step = i + 1 == series.size() || series[i + 1].name != s.name;
    if (s.start != procedures::Start::cold || !last_of_step) continue;
    const alignment::AccelCompensation c = procedures::coefficients_of(s.compensation, stored);
    for (const TrialRow& row : s.trials) {
      if (row.outcome != Outcome::pass) continue;
      const auto trial = std::find_if(trials.begin(), trials.end(), [&](const auto& t) {
        return t.step_name == s.name && t.trial_index == row.trial_index;
      });
      if (trial == trials.end() || trial->recording.empty()) continue;
      std::vector<alignment::ImuSample> samples = trial_samples(sources, *trial);
      ColdStartTrace trace;
      trace.series = s.name;
      trace.trial_index = row.trial_index;
      trace.compensation = s.compensation;
      one_second_means(samples, sources.imu->rate_hz, &trace.time_s, trace.raw_mps2);
      alignment::compensate(samples, c, trial->chamber_temp_c);
      one_second_means(samples, sources.imu->rate_hz, nullptr, trace.compensated_mps2);
      traces.push_back(std::move(trace));
    }
  }
  return traces;
}

// ---------------------------------------------------------------------------------------------
// Numbers and text.

// Shortest text that reads back as the same double; empty for NaN (a cell with no value).
std::string exact(double value) {
  if (std::isnan(value)) return {};
  // 32 chars hold the longest shortest-form double ("-2.2250738585072014e-308" has 24).
  char buffer[32];
  const auto result = std::to_chars(std::begin(buffer), std::end(buffer), value);
  return std::string(buffer, result.ptr);
}

// Three decimals, as the paper prints its headings and precisions (rounded to nearest); empty
// for NaN.
std::string fixed3(double value) {
  if (std::isnan(value)) return {};
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.3f", value);
  return buffer;
}

// Coefficients in their stored SI units: seven significant digits in a readable width.
std::string scientific(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6e", value);
  return buffer;
}

// Four significant digits: enough to read a micro-g coefficient of any order.
std::string significant4(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

std::string duration_text(double seconds) {
  char buffer[96];
  std::snprintf(buffer, sizeof buffer, "%.3f s (%.2f h)", seconds, seconds / alignment::hour);
  return buffer;
}

// Text from the store as Markdown that shows as itself: a '|' would end a table cell and a line
// end the row; '<' could start raw HTML, '[', ']' and '!' a link or an image that loads from the
// network, '&' an entity, and '\\', '`', '*', '_' and '~' would change how the rest reads. Each
// is backslash-escaped (CommonMark escapes any ASCII punctuation). Bytes that are not UTF-8
// (text stored before it was checked) show as U+FFFD, so the report is valid UTF-8 whatever
// the store holds.
std::string md_cell(std::string_view text) {
  std::string cell;
  for (const char c : devices::valid_utf8(text)) {
    if (std::string_view("|<>[]!&\\`*_~").find(c) != std::string_view::npos) {
      cell += '\\';
      cell += c;
    } else if (c == '\n' || c == '\r') {
      cell += ' ';
    } else {
      cell += c;
    }
  }
  return cell;
}

// Appends one cell to a Markdown table row: " text |", or " |" for an empty cell.
void append_cell(std::string& row, std::string_view text) {
  if (!text.empty()) row.append(" ").append(md_cell(text));
  row += " |";
}

// A CSV field quoted as RFC 4180 asks when it holds a separator, a quote or a line end; bytes
// that are not UTF-8 (stored before input was checked) as U+FFFD.
std::string csv_field(std::string_view raw) {
  std::string text = devices::valid_utf8(raw);
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string field = "\"";
  for (const char c : text) {
    if (c == '"') field += '"';
    field += c;
  }
  field += '"';
  return field;
}

// "x", "y" or "z" for a body axis index.
std::string axis_name(std::size_t axis) {
  constexpr const char* names[3] = {"x", "y", "z"};
  return axis < 3 ? names[axis] : "axis " + std::to_string(axis);
}

// ---------------------------------------------------------------------------------------------
// report.md

std::string start_title(procedures::Start start) {
  switch (start) {
    case procedures::Start::cold:
      return "Cold";
    case procedures::Start::warm:
      return "Warm";
    case procedures::Start::restart:
      return "Restart";
  }
  return "?";
}

// The series of one table shown with one compensation set: the columns of a paper-style table.
struct TableGroup {
  std::string table;
  CompensationSet compensation = CompensationSet::none;
  std::vector<const SeriesReport*> columns;
};

// Groups series by table (in order of first appearance), then by compensation set (likewise).
std::vector<TableGroup> group_tables(const std::vector<SeriesReport>& series) {
  std::vector<TableGroup> groups;
  std::vector<std::string> tables;
  for (const auto& s : series) {
    if (std::find(tables.begin(), tables.end(), s.table) == tables.end()) tables.push_back(s.table);
  }
  for (const auto& table : tables) {
    const std::size_t first_group = groups.size();
    for (const auto& s : series) {
      if (s.table != table) continue;
      auto group =
          std::find_if(groups.begin() + static_cast<std::ptrdiff_t>(first_group), groups.end(),
                       [&](const TableGroup& g) { return g.compensation == s.compensation; });
      if (group == groups.end()) {
        groups.push_back(TableGroup{table, s.compensation, {}});
        group = groups.end() - 1;
      }
      group->columns.push_back(&s);
    }
  }
  return groups;
}

// A column's title: its start, or with the series' name when two columns share a start.
std::string column_title(const TableGroup& group, const SeriesReport& series) {
  const auto same_start =
      std::count_if(group.columns.begin(), group.columns.end(),
                    [&](const SeriesReport* other) { return other->start == series.start; });
  if (same_start == 1) return start_title(series.start);
  return series.name + " (" + procedures::to_string(series.start) + ")";
}

// A row's heading cell: the value, marked when the row is not PASS; the outcome alone when the
// trial has no alignment with this set.
std::string heading_cell(const TrialRow& row) {
  if (std::isnan(row.heading_deg)) return procedures::to_string(row.outcome);
  std::string cell = fixed3(row.heading_deg);
  if (row.outcome != Outcome::pass) {
    cell += std::string(" (") + procedures::to_string(row.outcome) + ")";
  }
  return cell;
}

const TrialRow* find_row(const SeriesReport& series, std::size_t trial_index) {
  for (const auto& row : series.trials) {
    if (row.trial_index == trial_index) return &row;
  }
  return nullptr;
}

// The group's cold and warm series when it has exactly one of each (the paper's two columns).
std::optional<std::pair<const SeriesReport*, const SeriesReport*>> cold_and_warm(
    const std::vector<const SeriesReport*>& columns) {
  const SeriesReport* cold = nullptr;
  const SeriesReport* warm = nullptr;
  for (const auto* s : columns) {
    if (s->start == procedures::Start::restart) continue;  // a column of its own
    auto& slot = s->start == procedures::Start::cold ? cold : warm;
    if (slot != nullptr) return std::nullopt;
    slot = s;
  }
  if (cold == nullptr || warm == nullptr) return std::nullopt;
  return std::pair{cold, warm};
}

// Cold - warm heading error of the trial `index`, when both rows are PASS; NaN otherwise.
double cold_warm_difference(const SeriesReport& cold, const SeriesReport& warm, std::size_t index) {
  const TrialRow* c = find_row(cold, index);
  const TrialRow* w = find_row(warm, index);
  if (c == nullptr || w == nullptr || c->outcome != Outcome::pass || w->outcome != Outcome::pass) {
    return nan;
  }
  return c->error_deg - w->error_deg;
}

void write_table_group(std::string& md, const TableGroup& group, double accuracy_deg) {
  // Rows are matched by trial index: a series without that trial leaves its cells empty.
  std::vector<std::size_t> indices;
  std::vector<double> positions;
  for (const auto* series : group.columns) {
    for (const auto& row : series->trials) {
      if (std::find(indices.begin(), indices.end(), row.trial_index) == indices.end()) {
        indices.push_back(row.trial_index);
      }
      // Commanded positions are set values, so equal ones compare equal.
      if (std::find(positions.begin(), positions.end(), row.position_deg) == positions.end()) {
        positions.push_back(row.position_deg);
      }
    }
  }
  std::sort(indices.begin(), indices.end());
  const bool multi_position = positions.size() > 1;

  md += std::string("#### Compensation: ") + procedures::to_string(group.compensation) + "\n\n";
  if (positions.size() == 1) {
    md += "Turntable position (outer axis): " + fixed3(positions.front()) + " deg.\n\n";
  }
  std::string line = "|";
  std::string rule = "|";
  append_cell(line, "Trial");
  rule += "---:|";
  if (multi_position) {
    append_cell(line, "Position (deg)");
    rule += "---:|";
  }
  for (const auto* series : group.columns) {
    const std::string title = column_title(group, *series);
    append_cell(line, title + " heading (deg)");
    append_cell(line, title + " error (deg)");
    rule += "---:|---:|";
  }
  const auto pair = cold_and_warm(group.columns);
  if (pair) {
    append_cell(line, "Cold − warm (deg)");
    rule += "---:|";
  }
  md += line + "\n" + rule + "\n";
  std::vector<double> differences;

  for (const auto index : indices) {
    line = "|";
    append_cell(line, std::to_string(index + 1));
    std::string cells;
    std::optional<double> position;
    for (const auto* series : group.columns) {
      const TrialRow* row = find_row(*series, index);
      append_cell(cells, row ? heading_cell(*row) : "");
      append_cell(cells, row ? fixed3(row->error_deg) : "");
      if (row && !position) position = row->position_deg;
    }
    if (multi_position) append_cell(line, fixed3(*position));
    if (pair) {
      const double d = cold_warm_difference(*pair->first, *pair->second, index);
      append_cell(cells, fixed3(d));
      if (!std::isnan(d)) differences.push_back(d);
    }
    md += line + cells + "\n";
  }
  const ErrorStatistics difference = error_statistics(differences);

  // Statistics go in the error columns, the heading columns stay empty; a statistic that a
  // series does not have (no PASS row, or a precision of fewer than two) is left empty too.
  // The cold - warm column gets the statistics of its differences (n counts PASS pairs).
  const auto statistics_row = [&](const std::string& name, auto value) {
    line = "|";
    append_cell(line, name);
    if (multi_position) append_cell(line, "");
    for (const auto* series : group.columns) {
      append_cell(line, "");
      append_cell(line, value(series->statistics));
    }
    if (pair) append_cell(line, value(difference));
    md += line + "\n";
  };
  const auto if_any = [](const ErrorStatistics& s, double value) {
    return s.n > 0 ? fixed3(value) : std::string();
  };
  statistics_row("n (PASS)", [](const ErrorStatistics& s) { return std::to_string(s.n); });
  statistics_row("Mean error", [&](const ErrorStatistics& s) { return if_any(s, s.mean_deg); });
  statistics_row("Precision (1σ)", [](const ErrorStatistics& s) {
    return s.n > 1 ? fixed3(s.precision_deg) : std::string();
  });
  statistics_row("Max |error|", [&](const ErrorStatistics& s) { return if_any(s, s.max_abs_deg); });
  line = "|";
  append_cell(line, "Verdict (±" + fixed3(accuracy_deg) + ")");
  if (multi_position) append_cell(line, "");
  for (const auto* series : group.columns) {
    append_cell(line, "");
    append_cell(line, procedures::to_string(series_verdict(series->statistics, accuracy_deg)));
  }
  if (pair) append_cell(line, "");
  md += line + "\n\n";

  // What the compensation did not do, and compensated starts whose indicator still says ramp.
  bool flagged = false;
  for (const auto* series : group.columns) {
    for (const auto& row : series->trials) {
      std::string flags;
      if (row.ramp_left) {
        flags += "slope-bias indicator " + fixed3(row.slope_indicator_deg) + " deg, beyond 3σ (" +
                 fixed3(3.0 * row.slope_indicator_sigma_deg) + " deg): a ramp is left";
      }
      if (!row.note.empty()) flags += (flags.empty() ? "" : "; ") + md_cell(row.note);
      if (!flags.empty()) {
        md += "- " + md_cell(series->name) + " trial " + std::to_string(row.trial_index + 1) +
              ": " + flags + "\n";
        flagged = true;
      }
    }
  }
  if (flagged) md += "\n";
}

// One table's series with every compensation set side by side: mean ± precision and verdict.
void write_summary(std::string& md, const std::vector<TableGroup>& groups, std::size_t first,
                   std::size_t end, double accuracy_deg) {
  md +=
      "#### Compensation sets side by side\n\nMean error ± precision (1σ), deg, and the "
      "verdict against ±" +
      fixed3(accuracy_deg) + " deg.\n\n";
  std::string line = "|";
  std::string rule = "|";
  append_cell(line, "Series");
  rule += "---|";
  for (std::size_t g = first; g < end; ++g) {
    append_cell(line, procedures::to_string(groups[g].compensation));
    rule += "---:|";
  }
  md += line + "\n" + rule + "\n";
  // Rows by series name, in order of first appearance.
  std::vector<const SeriesReport*> rows;
  for (std::size_t g = first; g < end; ++g) {
    for (const auto* s : groups[g].columns) {
      if (std::none_of(rows.begin(), rows.end(), [&](auto* r) { return r->name == s->name; })) {
        rows.push_back(s);
      }
    }
  }
  for (const auto* row : rows) {
    line = "|";
    append_cell(line, row->name + " (" + procedures::to_string(row->start) + ")");
    for (std::size_t g = first; g < end; ++g) {
      const auto& columns = groups[g].columns;
      const auto s = std::find_if(columns.begin(), columns.end(),
                                  [&](const SeriesReport* c) { return c->name == row->name; });
      if (s == columns.end() || (*s)->statistics.n == 0) {
        append_cell(line, "");
        continue;
      }
      const ErrorStatistics& st = (*s)->statistics;
      append_cell(line, fixed3(st.mean_deg) + " ± " + (st.n > 1 ? fixed3(st.precision_deg) : "–") +
                            " " + procedures::to_string(series_verdict(st, accuracy_deg)));
    }
    md += line + "\n";
  }
  line = "|";
  append_cell(line, "Cold − warm mean");
  bool any = false;
  for (std::size_t g = first; g < end; ++g) {
    const auto pair = cold_and_warm(groups[g].columns);
    const bool both = pair && pair->first->statistics.n > 0 && pair->second->statistics.n > 0;
    append_cell(
        line,
        both ? fixed3(pair->first->statistics.mean_deg - pair->second->statistics.mean_deg) : "");
    any = any || both;
  }
  if (any) md += line + "\n";
  md += "\n";
}

void write_cross_validation(std::string& md, const CrossValidation& cv, double accuracy_deg) {
  md +=
      "Leave-one-out cross-validation: each cold start left out of the fit, compensated by "
      "the fit of the others; its residual ramp over the first " +
      duration_text(cv.window_s) + " and the heading error eq. 14 gives it:\n\n";
  md +=
      "| Start | Chamber (°C) | Ramp x (µg) | Ramp y (µg) | Ramp z (µg) | Heading here (deg) "
      "| Worst heading (deg) |\n|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& row : cv.rows) {
    md += "| " + std::to_string(row.record + 1) + " | " + fixed3(row.air_c);
    for (const double r : row.ramp_ug)
      md += " | " + significant4(r);
    md += " | " + fixed3(row.heading_deg) + " | " + fixed3(row.worst_heading_deg) + " |\n";
  }
  md += std::string("\nVerdict against the heading accuracy (±") + fixed3(accuracy_deg) +
        " deg, worst heading of every start): " + procedures::to_string(cv.verdict) + ".\n\n";
  md +=
      "RMS residual of the bin means (µg), one cubic per axis and one shared shape with a gain "
      "per axis (the paper's fit):\n\n| Axis | Per axis | Shared shape |\n|---|---:|---:|\n";
  for (std::size_t axis = 0; axis < 3; ++axis) {
    md += "| " + axis_name(axis) + " | " + significant4(cv.per_axis_rms_ug[axis]) + " | " +
          (cv.shared_fitted ? significant4(cv.shared_rms_ug[axis]) : std::string("—")) + " |\n";
  }
  md += "\n";
}

void write_calibration(std::string& md, const procedures::CoefficientSet& set,
                       const std::optional<CalibrationSpread>& spread,
                       const std::optional<CrossValidation>& cv, double accuracy_deg) {
  const bool slope = set.kind == procedures::CoefficientKind::slope;
  md += std::string("### ") + procedures::to_string(set.kind) + ", IMU " + md_cell(set.imu_serial) +
        "\n\n";
  md += "Source: " + md_cell(set.source) + ". Bias against the sensor " +
        (slope ? "rise above the chamber air (eq. 16, zero at the warm end of its range)"
               : "temperature (eq. 15)") +
        ": B = k0 + k1 T + k2 T^2 + k3 T^3.\n\n";
  if (slope && !std::isnan(set.air_min_c)) {
    md += "Fitted in chamber air from " + fixed3(set.air_min_c) + " to " + fixed3(set.air_max_c) +
          " °C; outside that, or for a start already above the fitted rise, it corrects "
          "nothing.\n\n";
  }
  md +=
      "| Axis | k0 (m/s^2) | k1 (m/s^2/°C) | k2 (m/s^2/°C^2) | k3 (m/s^2/°C^3) | k0 (µg) "
      "| k1 (µg/°C) | k2 (µg/°C^2) | k3 (µg/°C^3) | Fitted range (°C) | RMS residual (µg) "
      "| Max residual (µg) | Points |\n";
  md += "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& axis : set.axes) {
    const auto& cubic = axis.cubic;
    md += "| " + axis_name(axis.axis) + " |";
    for (const double k : cubic.k) {
      md += " " + scientific(k) + " |";
    }
    for (const double k : cubic.k) {
      md += " " + significant4(to_ug(k)) + " |";
    }
    char range[96];
    std::snprintf(range, sizeof range, "%.2f to %.2f", cubic.x_min, cubic.x_max);
    md += std::string(" ") + range + " | " + significant4(to_ug(cubic.rms_residual)) + " | " +
          significant4(to_ug(cubic.max_residual)) + " | " + std::to_string(cubic.points) + " |\n";
  }
  md += "\n";
  if (!spread) return;
  md += std::string("Spread of the accelerometer error over the whole ") +
        (slope ? "warm-up (after eq. 15)" : "temperature range") + ", max − min of " +
        std::to_string(spread->points) + " bin means, before and after this fit:\n\n";
  md += "| Axis | Before (mg) | After (mg) |\n|---|---:|---:|\n";
  for (std::size_t axis = 0; axis < 3; ++axis) {
    md += "| " + axis_name(axis) + " | " + fixed3(to_ug(spread->before_mps2[axis]) / 1000.0) +
          " | " + fixed3(to_ug(spread->after_mps2[axis]) / 1000.0) + " |\n";
  }
  md += "\n";
  if (cv) write_cross_validation(md, *cv, accuracy_deg);
}

std::string markdown(const CampaignReport& report) {
  const auto& campaign = report.campaign;
  std::string md = "# Campaign report: " + md_cell(campaign.name) + "\n\n";
  md += "- Campaign id: " + std::to_string(campaign.id) + "\n";
  md += std::string("- State: ") + procedures::to_string(campaign.state);
  if (!campaign.message.empty()) md += " (" + md_cell(campaign.message) + ")";
  md += "\n- File: " + md_cell(campaign.file) + "\n";
  md += "- Bench config: " + md_cell(campaign.bench_file) + "\n";
  md += "- IMU serial: " + md_cell(campaign.imu_serial) + "\n";
  md += "- Created (UTC): " + campaign.created_utc + "\n";
  md += "- Bench duration (bench clock; simulated time on a simulator): " +
        duration_text(campaign.bench_duration_s) + "\n";
  md += "- Wall duration: " + duration_text(campaign.wall_duration_s) + "\n\n";

  md += "## Heading accuracy\n\n";
  if (report.series.empty()) {
    md += "No series.\n\n";
  } else {
    md +=
        "Headings and errors in deg. Statistics over PASS trials only: precision is the sample "
        "standard deviation (n - 1) of the heading error, as in the paper's tables.\n\n";
  }
  const std::vector<TableGroup> groups = group_tables(report.series);
  for (std::size_t first = 0; first < groups.size();) {
    std::size_t end = first;
    while (end < groups.size() && groups[end].table == groups[first].table)
      ++end;
    md += "### Table: " + md_cell(groups[first].table) + "\n\n";
    for (std::size_t g = first; g < end; ++g)
      write_table_group(md, groups[g], report.accuracy_deg);
    if (end - first > 1) write_summary(md, groups, first, end, report.accuracy_deg);
    first = end;
  }

  md += "## Calibrations\n\n";
  if (report.calibrations.empty()) md += "None.\n\n";
  for (std::size_t i = 0; i < report.calibrations.size(); ++i) {
    write_calibration(
        md, report.calibrations[i], i < report.spreads.size() ? report.spreads[i] : std::nullopt,
        i < report.cross_validations.size() ? report.cross_validations[i] : std::nullopt,
        report.accuracy_deg);
  }

  md += "## Events\n\n";
  if (report.events.empty()) {
    md += "None.\n";
    return md;
  }
  // What interrupted the run, counted, before the whole history.
  std::size_t suspensions = 0;
  std::size_t pauses = 0;
  std::size_t repeats = 0;
  std::size_t interrupted = 0;
  for (const auto& event : report.events) {
    suspensions += event.kind == "suspend" ? 1 : 0;
    pauses += event.kind == "pause" ? 1 : 0;
    repeats += event.kind == "trial" && event.message.find("repeated") != std::string::npos;
    interrupted += event.kind == "recording" ? 1 : 0;
  }
  md += "Interruptions: " + std::to_string(suspensions) + " suspended for a device fault, " +
        std::to_string(pauses) + " paused by the operator, " + std::to_string(repeats) +
        " trials repeated for their data, " + std::to_string(interrupted) +
        " recordings kept as interrupted.\n\n";
  md += "| Bench time (s) | Wall time (UTC) | Kind | Message |\n|---:|---|---|---|\n";
  for (const auto& event : report.events) {
    md += "| " + fixed3(event.bench_time_s) + " | " + md_cell(event.wall_utc) + " | " +
          md_cell(event.kind) + " | " + md_cell(event.message) + " |\n";
  }
  return md;
}

// ---------------------------------------------------------------------------------------------
// report.csv and report.json

std::string csv(const CampaignReport& report) {
  std::string text =
      "campaign_id,series,table,start,compensation,trial,position_deg,middle_deg,inner_deg,"
      "truth_heading_deg,heading_deg,error_deg,slope_indicator_deg,outcome\n";
  const std::string id = std::to_string(report.campaign.id);
  for (const auto& series : report.series) {
    const std::string lead = id + "," + csv_field(series.name) + "," + csv_field(series.table) +
                             "," + procedures::to_string(series.start) + "," +
                             procedures::to_string(series.compensation) + ",";
    for (const auto& row : series.trials) {
      text += lead + std::to_string(row.trial_index);
      for (const double value :
           {row.position_deg, row.middle_deg, row.inner_deg, row.truth_heading_deg, row.heading_deg,
            row.error_deg, row.slope_indicator_deg}) {
        text += "," + exact(value);
      }
      text += std::string(",") + procedures::to_string(row.outcome) + "\n";
    }
  }
  return text;
}

// ordered_json keeps the keys in the documented order, which makes the file readable.
using Json = nlohmann::ordered_json;

// NaN (no alignment) is null: JSON has no NaN.
Json number(double value) {
  return std::isnan(value) ? Json(nullptr) : Json(value);
}

Json json(const CampaignReport& report) {
  const auto& c = report.campaign;
  Json root;
  root["campaign"] = {{"id", c.id},
                      {"name", c.name},
                      {"state", procedures::to_string(c.state)},
                      {"file", c.file},
                      {"imu_serial", c.imu_serial},
                      {"bench_duration_s", c.bench_duration_s},
                      {"wall_duration_s", c.wall_duration_s},
                      {"accuracy_deg", report.accuracy_deg}};
  Json series_list = Json::array();
  for (const auto& series : report.series) {
    Json trials = Json::array();
    for (const auto& row : series.trials) {
      trials.push_back({{"trial", row.trial_index},
                        {"position_deg", row.position_deg},
                        {"middle_deg", row.middle_deg},
                        {"inner_deg", row.inner_deg},
                        {"truth_heading_deg", row.truth_heading_deg},
                        {"heading_deg", number(row.heading_deg)},
                        {"error_deg", number(row.error_deg)},
                        {"slope_indicator_deg", number(row.slope_indicator_deg)},
                        {"slope_indicator_sigma_deg", number(row.slope_indicator_sigma_deg)},
                        {"ramp_left", row.ramp_left},
                        {"note", row.note},
                        {"outcome", procedures::to_string(row.outcome)}});
    }
    series_list.push_back({{"name", series.name},
                           {"table", series.table},
                           {"start", procedures::to_string(series.start)},
                           {"compensation", procedures::to_string(series.compensation)},
                           {"trials", std::move(trials)},
                           {"n", series.statistics.n},
                           {"mean_error_deg", series.statistics.mean_deg},
                           {"precision_deg", series.statistics.precision_deg},
                           {"max_abs_error_deg", series.statistics.max_abs_deg},
                           {"verdict", procedures::to_string(series_verdict(
                                           series.statistics, report.accuracy_deg))}});
  }
  root["series"] = std::move(series_list);
  Json calibrations = Json::array();
  for (const auto& set : report.calibrations) {
    Json axes = Json::array();
    for (const auto& axis : set.axes) {
      const auto& cubic = axis.cubic;
      axes.push_back({{"axis", axis_name(axis.axis)},
                      {"coefficients", cubic.k},
                      {"x_min", cubic.x_min},
                      {"x_max", cubic.x_max},
                      {"rms_residual", cubic.rms_residual},
                      {"max_residual", cubic.max_residual},
                      {"points", cubic.points}});
    }
    Json entry = {{"kind", procedures::to_string(set.kind)},
                  {"imu_serial", set.imu_serial},
                  {"source", set.source},
                  {"axes", std::move(axes)}};
    const std::size_t i = calibrations.size();
    if (i < report.spreads.size() && report.spreads[i]) {
      const auto& s = *report.spreads[i];
      entry["spread_before_mps2"] = s.before_mps2;
      entry["spread_after_mps2"] = s.after_mps2;
    }
    if (!std::isnan(set.air_min_c)) entry["air_c"] = {set.air_min_c, set.air_max_c};
    if (i < report.cross_validations.size() && report.cross_validations[i]) {
      const auto& cv = *report.cross_validations[i];
      Json rows = Json::array();
      for (const auto& row : cv.rows) {
        rows.push_back({{"start", row.record + 1},
                        {"chamber_c", row.air_c},
                        {"ramp_ug", row.ramp_ug},
                        {"heading_deg", number(row.heading_deg)},
                        {"worst_heading_deg", number(row.worst_heading_deg)}});
      }
      entry["cross_validation"] = {
          {"window_s", cv.window_s},
          {"starts", std::move(rows)},
          {"verdict", procedures::to_string(cv.verdict)},
          {"per_axis_rms_ug", cv.per_axis_rms_ug},
          {"shared_shape_rms_ug", cv.shared_fitted ? Json(cv.shared_rms_ug) : Json(nullptr)}};
    }
    calibrations.push_back(std::move(entry));
  }
  root["calibrations"] = std::move(calibrations);
  Json events = Json::array();
  for (const auto& event : report.events) {
    events.push_back({{"id", event.id},
                      {"wall_utc", event.wall_utc},
                      {"bench_time_s", event.bench_time_s},
                      {"kind", event.kind},
                      {"message", event.message}});
  }
  root["events"] = std::move(events);
  return root;
}

}  // namespace

ErrorStatistics error_statistics(std::span<const double> errors_deg) {
  ErrorStatistics s;
  s.n = errors_deg.size();
  if (s.n == 0) return s;
  double sum = 0.0;
  for (const double e : errors_deg) {
    sum += e;
    s.max_abs_deg = std::max(s.max_abs_deg, std::abs(e));
  }
  s.mean_deg = sum / static_cast<double>(s.n);
  if (s.n < 2) return s;
  // Two passes: the sum of squares about the mean, not sum(e^2) - n mean^2, which loses digits
  // when the errors share an offset much larger than their spread.
  double squares = 0.0;
  for (const double e : errors_deg) {
    squares += (e - s.mean_deg) * (e - s.mean_deg);
  }
  s.precision_deg = std::sqrt(squares / static_cast<double>(s.n - 1));
  return s;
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
  report.accuracy_deg = sources.accuracy_deg;

  const auto trials = store.trials(campaign_id);
  const auto steps = store.steps(campaign_id);
  for (const auto& step : steps) {
    report.step_names.push_back(step.name);
    if (step.kind != "series" && step.kind != "align") continue;
    std::vector<const procedures::TrialRecord*> step_trials;
    for (const auto& trial : trials) {
      if (trial.step_index == step.index) step_trials.push_back(&trial);
    }
    append_step_series(report.series, step, step_trials, find_plan(sources.campaign, step.name));
  }
  report.calibrations = store.campaign_coefficients(campaign_id);
  for (const auto& set : report.calibrations) {
    report.spreads.push_back(calibration_spread(store, campaign_id, steps, set));
    report.cross_validations.push_back(cross_validation(store, campaign_id, steps, set, sources));
  }
  report.events = store.events(campaign_id);
  report.monitor = store.monitor(campaign_id);
  if (!sources.dir.empty() && sources.imu != nullptr) {
    report.cold_starts =
        cold_start_traces(report.series, trials, sources,
                          procedures::latest_compensation(store, report.campaign.imu_serial));
  }
  return report;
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

procedures::Outcome series_verdict(const ErrorStatistics& statistics, double accuracy_deg) {
  const bool pass = statistics.n > 0 && std::abs(statistics.mean_deg) <= accuracy_deg &&
                    (statistics.n < 2 || statistics.precision_deg <= accuracy_deg);
  return pass ? Outcome::pass : Outcome::fail;
}

std::vector<std::filesystem::path> write_report(const CampaignReport& report,
                                                const std::filesystem::path& dir,
                                                ReportFiles files) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    throw std::system_error(ec.value(), std::generic_category(),
                            "write_report: cannot create the directory '" + dir.string() + "'");
  }
  // Each file is complete before the next starts; JSON indented for people who read it.
  std::vector<std::filesystem::path> written;
  if (files.md) {
    written.push_back(dir / "report.md");
    devices::write_file_atomically(written.back(), markdown(report), "write_report");
  }
  if (files.html) {
    const std::vector<Figure> figures = report_figures(report);
    written.push_back(dir / "report.html");
    devices::write_file_atomically(written.back(), report_html(report, markdown(report), figures),
                                   "write_report");
    const std::filesystem::path figure_dir = dir / "figures";
    std::filesystem::create_directories(figure_dir);
    for (const Figure& figure : figures) {
      written.push_back(figure_dir / (figure.id + ".svg"));
      devices::write_file_atomically(written.back(), figure.svg, "write_report");
    }
  }
  if (files.csv) {
    written.push_back(dir / "report.csv");
    devices::write_file_atomically(written.back(), csv(report), "write_report");
  }
  if (files.json) {
    written.push_back(dir / "report.json");
    devices::write_file_atomically(
        written.back(), json(report).dump(2, ' ', false, Json::error_handler_t::replace) + "\n",
        "write_report");
  }
  return written;
}

}  // namespace reports
