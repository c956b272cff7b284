#include "reports/report_md.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "alignment/units.hpp"
#include "reports/characterisation.hpp"
#include "reports/format.hpp"

namespace reports {
namespace {

using procedures::CompensationSet;
using procedures::Outcome;

// ---------------------------------------------------------------------------------------------
// Numbers and text.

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
  // Each table's series in one pass, the table found by its name: a results CSV may hold tens
  // of thousands of tables.
  std::vector<std::vector<const SeriesReport*>> tables;
  std::unordered_map<std::string_view, std::size_t> table_of;
  for (const auto& s : series) {
    const auto [it, added] = table_of.try_emplace(s.table, tables.size());
    if (added) tables.emplace_back();
    tables[it->second].push_back(&s);
  }
  std::vector<TableGroup> groups;
  for (const auto& members : tables) {
    const std::size_t first_group = groups.size();
    for (const SeriesReport* s : members) {
      // At most one group per compensation set: a search of three.
      auto group =
          std::find_if(groups.begin() + static_cast<std::ptrdiff_t>(first_group), groups.end(),
                       [&](const TableGroup& g) { return g.compensation == s->compensation; });
      if (group == groups.end()) {
        groups.push_back(TableGroup{s->table, s->compensation, {}});
        group = groups.end() - 1;
      }
      group->columns.push_back(s);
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

const TrialRow* find_row(const SeriesReport& series, std::size_t trial_index) {
  // Rows are in trial order, one per index from 0 unless a trial is missing: looked up there
  // first, so that a series of many rows is not searched once per row.
  if (trial_index < series.trials.size() && series.trials[trial_index].trial_index == trial_index) {
    return &series.trials[trial_index];
  }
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
  std::optional<double> first_position;
  bool multi_position = false;
  for (const auto* series : group.columns) {
    for (const auto& row : series->trials) {
      indices.push_back(row.trial_index);
      // Commanded positions are set values, so equal ones compare equal.
      if (!first_position) first_position = row.position_deg;
      multi_position = multi_position || row.position_deg != *first_position;
    }
  }
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());

  md += std::string("#### Compensation: ") + procedures::to_string(group.compensation) + "\n\n";
  if (first_position && !multi_position) {
    md += "Turntable position (outer axis): " + fixed3(*first_position) + " deg.\n\n";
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
      append_cell(cells, row ? md_heading_cell(*row) : "");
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
    append_cell(line, procedures::to_string(verdict_of(*series, accuracy_deg)));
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
      append_cell(line, md_statistics_cell(**s, accuracy_deg));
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
      "Leave-one-out cross-validation: each record left out of the fit, compensated by the fit "
      "of the others; its residual ramp over the first " +
      duration_text(cv.window_s) +
      " after power-on and the heading error eq. 14 gives it. A cold start's z is its worst "
      "heading over the turn-on scatter its peers at the same ambient show (";
  md += std::isnan(cv.predicted_sigma_deg)
            ? std::string("none: one cold start per ambient")
            : fixed3(cv.predicted_sigma_deg) + " deg per horizontal component, " +
                  std::to_string(cv.scatter_dof) + " degrees of freedom";
  md += "):\n\n";
  md +=
      "| Record | Start | Ambient (°C) | Off before (s) | Warm-up left | Ramp x (µg) | Ramp y (µg) "
      "| Ramp z (µg) | Heading here (deg) | Worst heading (deg) | z | Largest z | Verdict |\n"
      "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  for (const auto& row : cv.rows) {
    md += "| " + std::to_string(row.record + 1) + " | " + (row.cold ? "cold" : "restart") + " | " +
          fixed3(row.ambient_c) + " | " + significant4(row.off_s) + " | " + fixed3(row.warmup_left);
    for (const double r : row.ramp_ug)
      md += " | " + significant4(r);
    md += " | " + fixed3(row.heading_deg) + " | " + fixed3(row.worst_heading_deg) + " | " +
          (std::isnan(row.z) ? std::string("—") : fixed3(row.z)) + " | " +
          (std::isnan(row.max_z) ? std::string("—") : fixed3(row.max_z)) + " | " +
          (row.cold ? procedures::to_string(row.outcome) : "—") + " |\n";
  }
  md += "\nVerdict: " + std::string(procedures::to_string(cv.verdict)) +
        ". A cold start fails beyond its largest z, where a healthy calibration fails one of its "
        "cold starts by chance 1 % of the time (z^2 / 2 is F(2, dof) with the others' scatter; "
        "one cold start per ambient: its worst heading beyond the accuracy); the RMS of the "
        "cold starts' worst headings, " +
        fixed3(cv.rms_worst_heading_deg) + " deg, must be within the heading accuracy (±" +
        fixed3(accuracy_deg) + " deg).\n\n";
  md +=
      "Eq. 15 is fitted over one power-on, so its constant term carries that power-on's turn-on "
      "bias into every start. How much it can, the spread of the slope calibration's records' "
      "own levels about their ambient's mean (1-sigma, µg): x " +
      significant4(cv.turn_on_sigma_ug[0]) + ", y " + significant4(cv.turn_on_sigma_ug[1]) +
      ", z " + significant4(cv.turn_on_sigma_ug[2]) + ".\n\n";
  md +=
      "RMS residual of the bin means by warm-up left (µg), one cubic per axis and one shared "
      "shape with a gain per axis (the paper's fit):\n\n| Axis | Per axis | Shared shape |\n"
      "|---|---:|---:|\n";
  for (std::size_t axis = 0; axis < 3; ++axis) {
    md += "| " + axis_name(axis) + " | " + significant4(cv.per_axis_rms_ug[axis]) + " | " +
          (cv.shared_fitted ? significant4(cv.shared_rms_ug[axis]) : std::string("—")) + " |\n";
  }
  md += "\n";
}

// "value ±sigma" in `scale`'s unit.
std::string with_sigma(double value, double sigma, double scale) {
  return significant4(value / scale) + " ± " + significant4(sigma / scale);
}

// A triad's linear model: its bias and its row of k per axis, each with its 1-sigma.
void write_triad(std::string& md, const procedures::CoefficientSet& set) {
  const bool gyro = set.kind == procedures::CoefficientKind::gyro_triad;
  const SensorUnits& units = gyro ? gyro_units : accel_units;
  md += std::string("### ") + procedures::to_string(set.kind) + ", IMU " + md_cell(set.imu_serial) +
        "\n\n";
  md += "Source: " + md_cell(set.source) +
        ". The triad's linear model, output = bias + (I + k) input: k's diagonal is each axis' "
        "scale-factor error, k(i, j) axis i's sensitivity to the input along j (misalignment "
        "and non-orthogonality). k in ppm (1 ppm = 1 µrad = 0.206 arcsec); ± 1-sigma, from the "
        "fit's residuals (docs/characterisation.md).\n\n";
  md += std::string("| Axis | Bias (") + units.adev_unit +
        ") | k(i, x) (ppm) | k(i, y) (ppm) | k(i, z) (ppm) | RMS residual (" + units.adev_unit +
        ") | Max residual (" + units.adev_unit + ") |\n|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& axis : set.axes) {
    const procedures::TriadRow& t = axis.triad;
    md += "| " + axis_name(axis.axis) + " | " + with_sigma(t.bias, t.bias_sigma, units.adev_scale);
    for (std::size_t j = 0; j < 3; ++j)
      md += " | " + with_sigma(t.k[j], t.k_sigma[j], 1e-6);
    md += " | " + significant4(t.rms_residual / units.adev_scale) + " | " +
          significant4(t.max_residual / units.adev_scale) + " |\n";
  }
  md += "\n";
}

void write_calibration(std::string& md, const procedures::CoefficientSet& set,
                       const std::optional<CalibrationSpread>& spread,
                       const std::optional<CrossValidation>& cv, double accuracy_deg) {
  if (procedures::is_triad(set.kind)) {
    write_triad(md, set);
    return;
  }
  const bool slope = set.kind == procedures::CoefficientKind::slope;
  md += std::string("### ") + procedures::to_string(set.kind) + ", IMU " + md_cell(set.imu_serial) +
        "\n\n";
  const bool warmup = procedures::has_warmup_argument(set);
  md += "Source: " + md_cell(set.source) + ". " +
        (!slope   ? std::string("Bias against the sensor temperature T (eq. 15): B = k0 + k1 T + "
                                  "k2 T^2 + k3 T^3.")
         : warmup ? std::string("Warm-up bias against the warm-up left u (eq. 16): B = k1 u + "
                                "k2 u^2 + k3 u^3 at the reference ambient, each k moving with the "
                                "ambient by its ambient term.")
                  : std::string("Bias against the sensor's rise above the chamber air (eq. 16 "
                                "of builds before schema version 9): not applied by this build; "
                                "run calibrate-slope again.")) +
        "\n\n";
  if (warmup) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "Inner thermal state: time constant %.0f s powered, %.0f s unpowered. Ambient "
                  "(the IMU's temperature at power-on): fitted over %.2f to %.2f °C about %.2f "
                  "°C; a window more than %.1f °C outside is not corrected and is an ERROR.\n\n",
                  set.thermal.on_tau_s, set.thermal.off_tau_s, set.ambient_min_c, set.ambient_max_c,
                  set.ambient_ref_c, alignment::ambient_tolerance_c);
    md += text;
    md +=
        "| Axis | Ambient term of k1 (µg/°C) | of k2 (µg/°C) | of k3 (µg/°C) |\n"
        "|---|---:|---:|---:|\n";
    for (const auto& axis : set.axes) {
      md += "| " + axis_name(axis.axis) + " |";
      for (const double k : axis.ambient_k)
        md += " " + significant4(to_ug(k)) + " |";
      md += "\n";
    }
    md += "\n";
  }
  // The cubic's argument: a temperature, or the warm-up left (no unit).
  const std::string per = warmup ? "" : "/°C";
  md += "| Axis | k0 (m/s^2) | k1 (m/s^2" + per + ") | k2 (m/s^2" + per + (warmup ? "" : "^2") +
        ") | k3 (m/s^2" + per + (warmup ? "" : "^3") + ") | k0 (µg) | k1 (µg" + per + ") | k2 (µg" +
        per + (warmup ? "" : "^2") + ") | k3 (µg" + per + (warmup ? "" : "^3") +
        ") | Fitted range" + (warmup ? "" : " (°C)") +
        " | RMS residual (µg) | Max residual (µg) | Points |\n";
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

// One sensor's noise terms per axis.
void write_terms(std::string& md, const SensorUnits& s,
                 const std::array<alignment::NoiseTerms, 3>& terms) {
  for (std::size_t a = 0; a < 3; ++a) {
    md += std::string("| ") + s.name + " | " + axis_name(a) + " | " +
          term_text(terms[a].random_walk, s.random_walk_scale) + " | " +
          term_text(terms[a].bias_instability, s.adev_scale) + " | " +
          term_text(terms[a].rate_random_walk, s.rate_random_walk_scale) + " |\n";
  }
}

// One sensor's Allan deviation.
void write_adev(std::string& md, const SensorUnits& s,
                const std::vector<alignment::AllanPoint>& adev) {
  md += std::string("Allan deviation, ") + s.name + " (" + s.adev_unit + "):\n\n";
  md += "| τ (s) | Clusters | x | y | z | ± (1σ) |\n|---:|---:|---:|---:|---:|---:|\n";
  for (const alignment::AllanPoint& p : adev) {
    char row[160];
    std::snprintf(row, sizeof row, "| %.4g | %.0f | %.4g | %.4g | %.4g | %.1f %% |\n", p.tau_s,
                  p.clusters, p.adev.x() / s.adev_scale, p.adev.y() / s.adev_scale,
                  p.adev.z() / s.adev_scale, 100.0 * p.relative_error);
    md += row;
  }
  md += "\n";
}

std::string triple_text(const Eigen::Vector3d& v, double scale) {
  return significant4(v.x() / scale) + ", " + significant4(v.y() / scale) + ", " +
         significant4(v.z() / scale);
}

void write_static_record(std::string& md, const StaticRecordReport& r) {
  const StaticRecordFigures& f = r.figures;
  md += "### Static record: " + md_cell(r.step) + "\n\n";
  char head[160];
  std::snprintf(head, sizeof head, "%s start, %zu samples over %.3f h",
                procedures::to_string(r.start), f.samples, f.hours);
  md += std::string(head) + " (recording " + md_cell(r.recording) + ").\n\n";
  md +=
      "Noise terms read off the Allan deviation (IEEE Std 952 / 1293), ± the relative 1-sigma "
      "of the point they were read at, and that point's cluster time:\n\n";
  md += std::string("| Sensor | Axis | Random walk (") + gyro_units.random_walk_unit + "; " +
        accel_units.random_walk_unit + ") | Bias instability (" + gyro_units.adev_unit + "; " +
        accel_units.adev_unit + ") | Rate random walk (" + gyro_units.rate_random_walk_unit + "; " +
        accel_units.rate_random_walk_unit + ") |\n|---|---|---|---|---|\n";
  write_terms(md, gyro_units, f.gyro_terms);
  write_terms(md, accel_units, f.accel_terms);
  md += "\n";
  md += "- Mean bias at the table's attitude (x, y, z): gyros " +
        triple_text(f.gyro_bias, deg_per_hour) + " deg/h; accelerometers " +
        triple_text(f.accel_bias, micro_g) + " µg\n";
  if (f.in_run_means >= 2) {
    char means[96];
    std::snprintf(means, sizeof means, "%zu means of %g s", f.in_run_means, r.options.averaging_s);
    md += std::string("- In-run bias stability (1σ of ") + means + "): gyros " +
          triple_text(f.gyro_in_run_sigma, deg_per_hour) + " deg/h; accelerometers " +
          triple_text(f.accel_in_run_sigma, micro_g) + " µg\n";
  }
  if (f.warmup && f.warmup->status == alignment::Status::ok && r.options.warmup_band_mps2) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "- Warm-up time: %.0f s after power-on, the accelerometer "
                  "bias then within ±%.4g µg of its final level%s\n",
                  f.warmup->time_s, *r.options.warmup_band_mps2 / micro_g,
                  f.warmup->settled ? "" : " (not settled before the end: a lower bound)");
    md += text;
  }
  for (const std::string& w : f.warnings)
    md += "- Warning: " + md_cell(w) + "\n";
  md += "\n";
  write_adev(md, gyro_units, f.gyro_adev);
  write_adev(md, accel_units, f.accel_adev);
}

// "σ [low, high]" per axis, in `scale`'s unit.
std::string spread_cell(const alignment::Repeatability& r, double scale) {
  std::string cell;
  for (Eigen::Index a = 0; a < 3; ++a) {
    cell += (a > 0 ? "; " : "") + significant4(r.sigma(a) / scale) + " [" +
            significant4(r.sigma_low(a) / scale) + ", " + significant4(r.sigma_high(a) / scale) +
            "]";
  }
  return cell;
}

void write_repeatability(std::string& md, const std::vector<RepeatabilityReport>& list,
                         const std::string& serial) {
  md += "### Turn-on repeatability, IMU " + md_cell(serial) + "\n\n";
  md +=
      "The spread (1σ, n - 1) of the bias of each power-on of a warm series, its mean over the "
      "trial's window less what the IMU senses at the table's attitude, raw; x; y; z, with the "
      "interval of a standard deviation from n - 1 degrees of freedom at " +
      significant4(100.0 * repeatability_confidence) +
      " % confidence. It includes the window's white noise (ARW / sqrt(window)).\n\n";
  md +=
      "| Series | Power-ons | Window (s) | Hours | Gyros (deg/h) | Accelerometers (µg) |\n"
      "|---|---:|---:|---:|---|---|\n";
  for (const RepeatabilityReport& r : list) {
    md += "| " + md_cell(r.series) + " | " + std::to_string(r.gyro.n) + " | " +
          significant4(r.window_s) + " | " +
          fixed3(static_cast<double>(r.gyro.n) * r.window_s / 3600.0) + " | " +
          spread_cell(r.gyro, deg_per_hour) + " | " + spread_cell(r.accel, micro_g) + " |\n";
  }
  md += "\n";
}

}  // namespace

std::string md_heading_cell(const TrialRow& row) {
  if (std::isnan(row.heading_deg)) return procedures::to_string(row.outcome);
  std::string cell = fixed3(row.heading_deg);
  if (row.outcome != Outcome::pass) {
    cell += std::string(" (") + procedures::to_string(row.outcome) + ")";
  }
  return cell;
}

std::string md_statistics_cell(const SeriesReport& series, double accuracy_deg) {
  const ErrorStatistics& statistics = series.statistics;
  return fixed3(statistics.mean_deg) + " ± " +
         (statistics.n > 1 ? fixed3(statistics.precision_deg) : "–") + " " +
         procedures::to_string(verdict_of(series, accuracy_deg));
}

std::string report_md(const CampaignReport& report) {
  const auto& campaign = report.campaign;
  std::string md = "# Campaign report: " + md_cell(campaign.name) + "\n\n";
  md += "- Campaign id: " + std::to_string(campaign.id) + "\n";
  md += std::string("- State: ") + procedures::to_string(campaign.state);
  if (!campaign.message.empty()) md += " (" + md_cell(campaign.message) + ")";
  md += "\n- File: " + md_cell(campaign.file) + "\n";
  md += "- Bench config: " + md_cell(campaign.bench_file) + "\n";
  md += "- IMU serial: " + md_cell(campaign.imu_serial) + "\n";
  md += "- Created (UTC): " + campaign.created_utc + "\n";
  md += "- Software version: " + md_cell(software_version_text(campaign.software_version)) + "\n";
  md += "- Bench duration (bench clock; simulated time on a simulator): " +
        duration_text(campaign.bench_duration_s) + "\n";
  md += "- Wall duration: " + duration_text(campaign.wall_duration_s) + "\n\n";
  if (!report.missing.empty()) {
    md +=
        "The store of this campaign predates what a report needs of a run (schema version 5); "
        "it lacks:\n\n";
    for (const std::string& what : report.missing)
      md += "- " + md_cell(what) + "\n";
    md += "\n";
  }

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

  if (!report.static_records.empty() || !report.repeatability.empty()) {
    md += "## IMU characterisation\n\n";
    for (const StaticRecordReport& r : report.static_records)
      write_static_record(md, r);
    if (!report.repeatability.empty())
      write_repeatability(md, report.repeatability, campaign.imu_serial);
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

}  // namespace reports
