#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

#include "alignment/attitude.hpp"
#include "alignment/compensation.hpp"
#include "alignment/earth.hpp"
#include "alignment/imu_sample.hpp"
#include "procedures/bench.hpp"
#include "procedures/campaign.hpp"
#include "procedures/records.hpp"

/// One alignment trial: bring the IMU to its start (cold or warm), record the alignment window,
/// align it once per compensation set.
namespace procedures {

/// The part of an IMU's coefficients that a compensation set applies: none; or the triads and
/// eq. 15; or the triads, eq. 15 and eq. 16 (with its air domain).
alignment::ImuCompensation coefficients_of(CompensationSet set,
                                           const alignment::ImuCompensation& all);

/// Eq. 16's argument for a trial's window: the warm-up left at its power-on, from the trial's
/// power history and the set's time constants, and the IMU's temperature at that power-on (the
/// window's first when the bench did not see the power-on).
alignment::WarmupArgument warmup_argument(const TrialRecord& trial,
                                          const alignment::WarmupCompensation& set);

/// Eq. 16's hysteresis along a series, one trial on: whether `trial`'s ambient is inside the
/// set's ambients given the state before it (a trial that did not align leaves it as it was).
bool slope_inside_after(const TrialRecord& trial, const alignment::ImuCompensation& coefficients,
                        bool was_inside);

/// The same over `earlier` (trials of the series before this one, in order); true before the
/// first.
bool slope_was_inside(std::span<const TrialRecord> earlier,
                      const alignment::ImuCompensation& coefficients);

/// Aligns one trial's recorded window once per compensation set, each from its own copy of the
/// raw samples. A set whose coefficients are missing gives an ERROR record naming them; with
/// temperature+slope, a window outside eq. 16's domain (slope_use(); `was_inside`: the series'
/// hysteresis) is aligned without it and is ERROR with the verdict as its message, so it never
/// counts as a compensated result.
std::vector<AlignmentRecord> align_window(std::span<const alignment::ImuSample> samples,
                                          const alignment::Site& site,
                                          const AlignSettings& settings,
                                          std::span<const CompensationSet> sets,
                                          const alignment::ImuCompensation& coefficients,
                                          const TrialRecord& trial, bool was_inside);

/// The IMU's attitude on the table (the mounting convention of docs/device-profiles.md) from
/// the turntable's encoder angles.
alignment::Euler attitude_of(const devices::TurntableState& table);

/// Brings the IMU to the series' start (cold, warm or restart) at trial `trial_index`'s position,
/// records the window to `recording` (a candump log) and aligns it (`was_inside`: eq. 16's
/// hysteresis, slope_was_inside()). Device faults and a stopped IMU
/// stream throw; a window with losses beyond the bench's limit comes back as outcome ERROR (to be
/// repeated).
TrialRecord run_series_trial(Bench& bench, const SeriesStep& series, std::size_t trial_index,
                             const std::filesystem::path& recording,
                             const alignment::ImuCompensation& coefficients,
                             bool was_inside = true);

/// Records one window at the bench's current state and aligns it: what a series trial does
/// after its start, and what an `align` step is. With `power_on`, the window starts at
/// power-on: the recording starts first, then the IMU is switched on.
TrialRecord record_and_align(Bench& bench, const AlignSettings& settings,
                             std::span<const CompensationSet> sets, const Position& position,
                             const std::filesystem::path& recording,
                             const alignment::ImuCompensation& coefficients, bool power_on,
                             bool was_inside = true);

/// Samples in a window of `duration_s` at `rate_hz`, both ends included.
std::size_t window_samples(double duration_s, double rate_hz);

}  // namespace procedures
