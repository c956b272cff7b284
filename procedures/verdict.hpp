#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "procedures/enums.hpp"
#include "procedures/records.hpp"

/// A series' statistics and its verdict against the IMU's heading accuracy: judged by the runner
/// when the series ends and stored with its step, and shown as stored by the reports (OpenHTF's
/// measurement kept with its limit and outcome; docs/report-format.md).
namespace procedures {

/// Mean, precision and max |error| of a set of heading errors [deg].
struct ErrorStatistics {
  std::size_t n = 0;
  double mean_deg = 0.0;
  double precision_deg = 0.0;  ///< sample standard deviation (n - 1); 0 for n < 2
  double max_abs_deg = 0.0;
};
/// The statistics of `errors_deg`.
ErrorStatistics error_statistics(std::span<const double> errors_deg);

/// A series' verdict against the IMU's specified heading accuracy: PASS when it has a PASS
/// trial, |mean error| <= accuracy and (with two or more) precision <= accuracy; else FAIL.
Outcome series_verdict(const ErrorStatistics& statistics, double accuracy_deg);

/// The outcome of a trial's alignment with `set` as a series row shows it: the trial's own when
/// the trial is ERROR or ABORTED (a data fault voids its window), ERROR when the trial has no
/// alignment with the set (it was not made), else the alignment's.
Outcome row_outcome(const TrialRecord& trial, CompensationSet set);

/// The verdict of the series of `trials` with `set` (statistics over its PASS rows).
Outcome series_verdict(std::span<const TrialRecord> trials, CompensationSet set,
                       double accuracy_deg);

}  // namespace procedures
