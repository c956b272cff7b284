#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "procedures/store.hpp"
#include "reports/report.hpp"

/// Exports for re-analysis elsewhere (MATLAB, Python): the samples of every trial.
namespace reports {

/// Decodes every stored trial's recording (trial_samples) and writes its samples as
/// DIR/samples/STEP-NNN.csv (NNN the 1-based trial) in the recording format
/// (docs/recording-format.md): raw, as the IMU sent them; the coefficients to compensate them are
/// in report.json. A trial without a recording (it failed before recording) is left out. \return
/// the files written, in trial order. \throws std::invalid_argument without sources.dir and
/// sources.imu; devices::InputError naming a recording that cannot be read; std::system_error on an
/// I/O error.
std::vector<std::filesystem::path> write_trial_samples(const procedures::Store& store,
                                                       std::int64_t campaign_id,
                                                       const ReportSources& sources,
                                                       const std::filesystem::path& dir);

}  // namespace reports
