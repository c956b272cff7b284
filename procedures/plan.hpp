#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "procedures/bench_setup.hpp"
#include "procedures/campaign.hpp"

/// What a campaign will do before it does it: the calibrations it needs first, its trials, and
/// how long it takes on real hardware (`bench run --dry-run`).
namespace procedures {

/// One step of a plan.
struct PlannedStep {
  std::size_t index = 0;
  std::string name;
  std::string kind;
  std::size_t units = 0;             ///< trials (series, align) or records (calibrations); soaks 0
  double estimated_s = 0;            ///< on real hardware [s]
  std::vector<std::string> details;  ///< one line per trial or record
};

/// A campaign's plan.
struct Plan {
  std::vector<PlannedStep> steps;
  std::size_t units = 0;
  double estimated_s = 0.0;
};

/// Trials or records of a step (what progress counts): 0 for a soak.
std::size_t units_of(const Step& step) noexcept;

/// Coefficient kinds a step needs before it can run.
std::vector<CoefficientKind> needs(const Step& step);
/// Coefficient kinds a step makes.
std::vector<CoefficientKind> makes(const Step& step);

/// The campaign with the calibrations it needs first: for every kind a step needs that neither
/// `available` (the store, an imported file) nor an earlier step provides, the steps of the
/// campaign's `calibrations` file for that kind are put in front (recursively: a slope
/// calibration needs the temperature one). \throws devices::InputError naming the campaign
/// file and the step when a needed kind has no source.
Campaign with_calibrations(const Campaign& campaign, const BenchSetup& bench,
                           const std::function<bool(CoefficientKind)>& available);

/// The plan of a campaign on a bench: every step with its trials and the duration on real
/// hardware, from the chamber's ramp limit and stable time, the turntable's rate limits, and
/// the soaks, preheats and windows the campaign asks for.
Plan make_plan(const Campaign& campaign, const BenchSetup& bench);

/// The plan as text for a technician: one block per step, the total at the end.
std::string format_plan(const Plan& plan);

/// "3 h 25 min", "12 min 5 s", "40 s".
std::string format_duration(double seconds);

}  // namespace procedures
