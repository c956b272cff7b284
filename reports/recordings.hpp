#pragma once

#include <functional>
#include <vector>

#include "alignment/compensation.hpp"
#include "alignment/imu_sample.hpp"
#include "procedures/records.hpp"
#include "reports/report.hpp"

/// The report's reading of the raw recordings: a trial's samples, and the cold-start traces
/// (the paper's Figs 7-9) drawn from them.
namespace reports {

/// The samples of a trial's recording: sources.dir/recordings/ its `recording`, decoded as
/// sources.imu frames it. \throws std::invalid_argument without sources.dir and sources.imu;
/// devices::InputError naming a recording that cannot be read.
std::vector<alignment::ImuSample> trial_samples(const ReportSources& sources,
                                                const procedures::TrialRecord& trial);

/// The compensation a trial's alignment with a set used (the coefficient sets it recorded).
using TrialCompensation = std::function<alignment::ImuCompensation(const procedures::TrialRecord&,
                                                                   procedures::CompensationSet)>;

/// The one-second accelerometer traces of the PASS trials of each cold series, raw and with the
/// compensation of the step's last series (its most compensated set), as `compensation_of`
/// gives it for each trial. A recording that is not there (a store copied without its
/// recordings/) is skipped and its name added to `absent`. `series` is in build_report's order (a
/// step's series together). \throws devices::InputError for a recording that cannot be read.
std::vector<ColdStartTrace> cold_start_traces(const std::vector<SeriesReport>& series,
                                              const std::vector<procedures::TrialRecord>& trials,
                                              const ReportSources& sources,
                                              const TrialCompensation& compensation_of,
                                              std::vector<std::string>& absent);

}  // namespace reports
