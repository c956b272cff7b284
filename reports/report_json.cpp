#include "reports/report_json.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "reports/format.hpp"

namespace reports {
namespace {

// ordered_json keeps the keys in the documented order, which makes the file readable.
using Json = nlohmann::ordered_json;

// NaN (no alignment) is null: JSON has no NaN.
Json number(double value) {
  return std::isnan(value) ? Json(nullptr) : Json(value);
}

Json json(const CampaignReport& report) {
  const auto& c = report.campaign;
  Json root;
  root["campaign"] = {
      {"id", c.id},
      {"name", c.name},
      {"state", procedures::to_string(c.state)},
      {"file", c.file},
      {"imu_serial", c.imu_serial},
      // null: not recorded (a store written before schema version 6)
      {"software_version", c.software_version.empty() ? Json(nullptr) : Json(c.software_version)},
      {"bench_duration_s", c.bench_duration_s},
      {"wall_duration_s", c.wall_duration_s},
      {"accuracy_deg", report.accuracy_deg}};
  root["missing"] = report.missing;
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
                        {"slope_use", procedures::to_string(row.slope_use)},
                        {"outcome", procedures::to_string(row.outcome)}});
    }
    series_list.push_back(
        {{"name", series.name},
         {"table", series.table},
         {"start", procedures::to_string(series.start)},
         {"compensation", procedures::to_string(series.compensation)},
         {"trials", std::move(trials)},
         {"n", series.statistics.n},
         {"mean_error_deg", series.statistics.mean_deg},
         {"precision_deg", series.statistics.precision_deg},
         {"max_abs_error_deg", series.statistics.max_abs_deg},
         {"verdict", procedures::to_string(verdict_of(series, report.accuracy_deg))}});
  }
  root["series"] = std::move(series_list);
  Json calibrations = Json::array();
  for (const auto& set : report.calibrations) {
    Json axes = Json::array();
    for (const auto& axis : set.axes) {
      if (procedures::is_triad(set.kind)) {
        // SI: m/s^2 or rad/s; k dimensionless.
        const procedures::TriadRow& t = axis.triad;
        axes.push_back({{"axis", axis_name(axis.axis)},
                        {"bias", t.bias},
                        {"k", t.k},
                        {"bias_sigma", t.bias_sigma},
                        {"k_sigma", t.k_sigma},
                        {"rms_residual", t.rms_residual},
                        {"max_residual", t.max_residual}});
        continue;
      }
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
    if (procedures::has_warmup_argument(set)) {
      entry["thermal_tau_s"] = {{"on", set.thermal.on_tau_s}, {"off", set.thermal.off_tau_s}};
      entry["ambient_c"] = {
          {"min", set.ambient_min_c}, {"max", set.ambient_max_c}, {"reference", set.ambient_ref_c}};
    }
    if (i < report.cross_validations.size() && report.cross_validations[i]) {
      const auto& cv = *report.cross_validations[i];
      Json rows = Json::array();
      for (const auto& row : cv.rows) {
        rows.push_back(
            {{"record", row.record + 1},
             {"start", row.cold ? "cold" : "restart"},
             {"ambient_c", number(row.ambient_c)},
             {"off_s", number(row.off_s)},
             {"warmup_left", number(row.warmup_left)},
             {"ramp_ug", row.ramp_ug},
             {"heading_deg", number(row.heading_deg)},
             {"worst_heading_deg", number(row.worst_heading_deg)},
             {"z", number(row.z)},
             {"max_z", number(row.max_z)},
             {"verdict", row.cold ? Json(procedures::to_string(row.outcome)) : Json(nullptr)}});
      }
      entry["cross_validation"] = {
          {"window_s", cv.window_s},
          {"records", std::move(rows)},
          {"predicted_sigma_deg", number(cv.predicted_sigma_deg)},
          {"scatter_dof", cv.scatter_dof},
          {"rms_worst_heading_deg", number(cv.rms_worst_heading_deg)},
          {"turn_on_sigma_ug",
           {number(cv.turn_on_sigma_ug[0]), number(cv.turn_on_sigma_ug[1]),
            number(cv.turn_on_sigma_ug[2])}},
          {"verdict", procedures::to_string(cv.verdict)},
          {"per_axis_rms_ug", cv.per_axis_rms_ug},
          {"shared_shape_rms_ug", cv.shared_fitted ? Json(cv.shared_rms_ug) : Json(nullptr)}};
    }
    calibrations.push_back(std::move(entry));
  }
  root["calibrations"] = std::move(calibrations);
  Json records = Json::array();
  for (const StaticRecordReport& r : report.static_records) {
    records.push_back({{"step", r.step},
                       {"start", procedures::to_string(r.start)},
                       {"recording", r.recording},
                       {"figures", static_record_json(r.figures, r.options, true)}});
  }
  Json repeatability = Json::array();
  const auto spread = [](const alignment::Repeatability& r, double scale) {
    const auto triple = [scale](const Eigen::Vector3d& v) {
      return Json{v.x() / scale, v.y() / scale, v.z() / scale};
    };
    return Json{{"mean", triple(r.mean)},
                {"sigma", triple(r.sigma)},
                {"sigma_low", triple(r.sigma_low)},
                {"sigma_high", triple(r.sigma_high)}};
  };
  for (const RepeatabilityReport& r : report.repeatability) {
    repeatability.push_back({{"series", r.series},
                             {"power_ons", r.gyro.n},
                             {"window_s", r.window_s},
                             {"hours", static_cast<double>(r.gyro.n) * r.window_s / 3600.0},
                             {"confidence", repeatability_confidence},
                             {"gyro_dph", spread(r.gyro, deg_per_hour)},
                             {"accel_ug", spread(r.accel, micro_g)}});
  }
  root["characterisation"] = {{"imu_serial", c.imu_serial},
                              {"static_records", std::move(records)},
                              {"repeatability", std::move(repeatability)}};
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

std::string report_json(const CampaignReport& report) {
  // Indented for people who read it.
  return json(report).dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace reports
