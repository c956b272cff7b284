#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "alignment/cubic.hpp"
#include "alignment/imu_sample.hpp"
#include "alignment/status.hpp"

/// The accelerometers' warm-up after power-on and its compensation, eq. 16 (docs/alignment.md,
/// section 6): the argument is the warm-up left, what the unit's power history and its own
/// inner thermal time constants say of its inner state, never the chamber's reading.
namespace alignment {

/// The time constants of a unit's inner thermal state [s]: it settles with on_tau_s while
/// powered and relaxes with off_tau_s while not. Identified per unit by fit_warmup().
struct ThermalConstants {
  double on_tau_s = std::numeric_limits<double>::quiet_NaN();
  double off_tau_s = std::numeric_limits<double>::quiet_NaN();
};

/// How a unit was switched before its last power-on: durations [s], oldest first, a powered
/// interval positive and an unpowered one negative; the last is the unpowered interval that
/// ended at the power-on. What the unit was before the first interval is not known.
struct PowerHistory {
  std::vector<double> intervals_s;
};

/// The warm-up left at a power-on: 1 for a unit soaked unpowered, 0 for a fully warm one. The
/// unknown state before the history bounds it to [lo, hi].
struct WarmupLeft {
  double lo = 0.0;
  double hi = 1.0;
  double mid() const noexcept { return 0.5 * (lo + hi); }
};

/// The warm-up left at the power-on that ends `history`, for a unit of `constants`: the inner
/// state w (1 - warm-up left) settles as 1 - (1 - w) exp(-t / on_tau_s) while powered and
/// relaxes as w exp(-t / off_tau_s) while not, from anywhere in [0, 1] before the history.
WarmupLeft warmup_left(const PowerHistory& history, const ThermalConstants& constants);

/// What eq. 16 needs of a window: the warm-up left at its power-on, and the ambient as the unit
/// knows it, its own temperature at that power-on [deg C].
struct WarmupArgument {
  WarmupLeft at_power_on;
  double ambient_c = std::numeric_limits<double>::quiet_NaN();
};

/// Eq. 16 of one unit: per accelerometer axis, the warm-up bias as a cubic in the warm-up left
/// u = u0 exp(-t / on_tau_s) (t: the time since power-on, u0: at the power-on), zero at u = 0
/// (the warm level is eq. 15's), whose coefficients move linearly with the ambient:
/// bias_k = sum_j (k_kj + ambient_k_kj (ambient - ambient_ref_c)) u^j, j = 1..3.
struct WarmupCompensation {
  ThermalConstants thermal;
  /// The cubics at ambient_ref_c against u over [0, u_max] [m/s^2]; k[0] is 0.
  std::array<Cubic, 3> axes;
  /// d k_j / d ambient per axis, j = 1..3 (index j - 1) [m/s^2 per deg C]; zero when the
  /// calibration saw one ambient only.
  std::array<std::array<double, 3>, 3> ambient_k{};
  double ambient_ref_c = 0.0;
  /// The ambients it was fitted over [deg C]: outside them by more than
  /// ambient_tolerance_c it is not applied.
  double ambient_min_c = 0.0;
  double ambient_max_c = 0.0;

  /// The warm-up bias at warm-up left u and ambient, both held inside the fitted ranges.
  Eigen::Vector3d bias(double u, double ambient_c) const;
  /// The warm-up left at `time_on_s` after a power-on that left `at_power_on` of it.
  double left_after(double at_power_on, double time_on_s) const;
};

/// How far outside the fitted ambients a window may start and still be corrected [deg C]: the
/// chamber's stable band (0.2 deg C) that the calibration's soaked starts spread over, plus a
/// reading count (0.1 deg C).
inline constexpr double ambient_tolerance_c = 0.3;
/// The hysteresis of that edge [deg C]: a series that left the domain comes back only
/// ambient_hysteresis_c inside the tolerance, so readings at the edge do not flip it.
inline constexpr double ambient_hysteresis_c = 0.1;
/// The largest uncertainty of eq. 16's correction over a window that an unknown power history
/// may leave: half the spread of its change from the window's start to its end over the
/// warm-up left's bounds [m/s^2]. 2 micro-g is 0.006 deg of heading at 29.5 deg (eq. 14), a
/// tenth of the white-noise floor of a 300 s alignment.
inline constexpr double warmup_state_tolerance_mps2 = 2e-6 * 9.80665;

/// Whether eq. 16 corrects a window, and why not: the verdict an alignment records.
enum class SlopeUse {
  applied,          ///< inside the set's domain
  no_set,           ///< no eq. 16 part in the compensation
  ambient_outside,  ///< the unit's ambient is outside the fitted ambients beyond the tolerance
  state_unknown,    ///< the power history leaves the warm-up left too uncertain
};
/// A sentence saying why eq. 16 was not applied; empty for applied and no_set.
const char* describe(SlopeUse use) noexcept;

/// Whether an ambient is inside a set's ambients, with the tolerance and, for a series whose
/// previous window was outside (`was_inside` false), the hysteresis.
bool ambient_inside(const WarmupCompensation& set, double ambient_c, bool was_inside) noexcept;

/// The verdict for a window of `window_s` whose first sample is `window_start_s` after its
/// power-on, the series' previous window having been inside the domain (`was_inside`, the
/// hysteresis) or not. A window whose largest possible correction changes by no more than
/// warmup_state_tolerance_mps2 over it is applied whatever its ambient and history: neither can
/// make that correction wrong by more.
SlopeUse slope_use(const WarmupCompensation& set, const WarmupArgument& argument,
                   double window_start_s, double window_s, bool was_inside = true);

/// One bin of a slope calibration record: the mean error after eq. 15 over `weight` samples
/// around `t_s` after the power-on.
struct WarmupBin {
  double t_s = 0.0;
  Eigen::Vector3d error = Eigen::Vector3d::Zero();  ///< [m/s^2]
  double weight = 0.0;
};

/// One record of a slope calibration: a cold start or a restart, recorded from power-on.
struct WarmupRecord {
  std::vector<WarmupBin> bins;
  PowerHistory history;
  double ambient_c = 0.0;  ///< the unit's temperature at the power-on [deg C]
};

/// Result of fit_warmup().
struct WarmupFit {
  Status status = Status::ok;
  WarmupCompensation set;
  /// Per record: its level, the error it settles to (turn-on bias plus eq. 15's residual at its
  /// ambient), which the fit takes out of it [m/s^2].
  std::vector<Eigen::Vector3d> levels;
  double cost = 0.0;  ///< weighted sum of squared residuals over the axes [(m/s^2)^2]
};

/// The range the time constants are searched over [s].
inline constexpr double min_thermal_tau_s = 30.0;
inline constexpr double max_thermal_tau_s = 20000.0;

/// Fits eq. 16 to calibration records: the time constants by a search of the weighted residual
/// (each record's own level and the warm-up proportional to what is left of it solved for every
/// pair), then the cubics. The ambient terms are fitted when the ambients of the records after at
/// least half an hour off span more than 1 deg C. `near`: search only
/// around these constants (a refit of nearly the same records, as a leave-one-out is).
/// Refuses no records (empty_input), a NaN (non_finite), records that do not pin the constants
/// (too_few_distinct: fewer than two distinct off times before a power-on) and constants found
/// at the edge of the search range or singular normal equations (ill_conditioned).
WarmupFit fit_warmup(std::span<const WarmupRecord> records,
                     const std::optional<ThermalConstants>& near = std::nullopt);

/// A record's residual against a set: each bin's error less the set's bias at its warm-up
/// left and less `level` [m/s^2].
std::vector<Eigen::Vector3d> warmup_residuals(const WarmupCompensation& set,
                                              const WarmupRecord& record,
                                              const Eigen::Vector3d& level);

}  // namespace alignment
