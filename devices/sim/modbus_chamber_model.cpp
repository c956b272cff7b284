#include "devices/sim/modbus_chamber_model.hpp"

#include <algorithm>

namespace devices::sim {

using modbus::Register;

ChamberModel::ChamberModel(const modbus::RegisterMap& map, World& world)
    : world_(&world),
      temperature_(&map.at("temperature")),
      set_point_(&map.at("set_point")),
      working_set_point_(map.find("working_set_point")),
      units_(map.find("units")),
      ramp_action_(map.find("ramp_action")),
      ramp_scale_(map.find("ramp_scale")),
      ramp_rate_(map.find("ramp_rate")),
      heat_power_(map.find("heat_power")),
      cool_power_(map.find("cool_power")) {
  for (const Register* r : {set_point_, units_, ramp_action_, ramp_scale_, ramp_rate_}) {
    if (r != nullptr) control_regs_.push_back(r);
  }
  // A change of decimals changes what the set point's count means.
  for (const Register& r : map.registers) {
    if (!r.decimals_from.empty()) control_regs_.push_back(&map.at(r.decimals_from));
  }
}

bool ChamberModel::fahrenheit(const RegisterImage& image) const {
  return units_ != nullptr && image.raw(*units_) == *units_->value_of("fahrenheit");
}

void ChamberModel::apply(const RegisterImage& image) {
  const bool f = fahrenheit(image);
  const double shown = image.get(*set_point_);
  const double set_point_c = f ? (shown - 32.0) / 1.8 : shown;
  double ramp_c_per_s = 0.0;
  if (ramp_action_ != nullptr && ramp_rate_ != nullptr) {
    const std::int64_t action = image.raw(*ramp_action_);
    if (action == *ramp_action_->value_of("set_point") ||
        action == *ramp_action_->value_of("both")) {
      const bool per_hour =
          ramp_scale_ != nullptr && image.raw(*ramp_scale_) == *ramp_scale_->value_of("per_hour");
      const double per_unit_time = image.get(*ramp_rate_) / (f ? 1.8 : 1.0);
      ramp_c_per_s = per_unit_time / (per_hour ? 3600.0 : 60.0);
    }
  }
  world_->set_chamber_control(set_point_c, ramp_c_per_s);
}

void ChamberModel::start(RegisterImage& image) {
  apply(image);
}

void ChamberModel::refresh(RegisterImage& image) {
  const bool f = fahrenheit(image);
  auto shown = [f](double c) { return f ? c * 1.8 + 32.0 : c; };
  const double air = world_->air_reading_c();
  const double working = world_->working_set_point_c();
  image.set(*temperature_, shown(air));
  if (working_set_point_ != nullptr) image.set(*working_set_point_, shown(working));
  // Output power, indicative: full power 2 deg C away from the working set point.
  const double effort = std::clamp((working - air) / 2.0, -1.0, 1.0);
  if (heat_power_ != nullptr) image.set(*heat_power_, std::max(effort, 0.0));
  if (cool_power_ != nullptr) image.set(*cool_power_, std::max(-effort, 0.0));
}

void ChamberModel::written(RegisterImage& image, const modbus::Request& req) {
  for (const Register* r : control_regs_) {
    if (req.table == r->table && r->address < req.address + req.count &&
        req.address < r->address + r->width()) {
      apply(image);
      return;
    }
  }
}

}  // namespace devices::sim
