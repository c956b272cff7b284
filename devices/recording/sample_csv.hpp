#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <span>
#include <string_view>
#include <vector>

#include "alignment/imu_sample.hpp"

namespace devices::recording {

/// The columns of a sample CSV file, in the order the writer puts them (see
/// docs/recording-format.md). A reader maps them by name, so any order is accepted.
inline constexpr std::array<std::string_view, 8> sample_csv_columns = {
    "t_s",      "dtheta_x_rad", "dtheta_y_rad", "dtheta_z_rad",
    "dv_x_mps", "dv_y_mps",     "dv_z_mps",     "temp_c"};

/// Largest accepted relative difference of a sample interval from the first one. Time stamps
/// come from the IMU's sample counter: anything larger is a lost or repeated sample.
inline constexpr double sample_interval_tolerance = 1e-3;

/// Writes samples as CSV atomically (devices::write_file_atomically): a temporary file beside
/// `file`, synced, then renamed over it.
///
/// Numbers take the shortest form that reads back to the identical double.
/// \throws std::system_error naming the path when the file cannot be written.
void write_samples_csv(const std::filesystem::path& file,
                       std::span<const alignment::ImuSample> samples);

/// Reads a sample CSV file, checking every row: fields, finite numbers, regular time.
///
/// \throws devices::InputError naming the file, "line N" and the reason; no bad row is skipped.
/// Also for what is not a readable regular file (devices::TextLineReader's guards).
std::vector<alignment::ImuSample> read_samples_csv(const std::filesystem::path& file);

/// As above, row by row in the memory of one line whatever the file's length: each sample goes
/// to `on_sample` as its row is read and checked (a fault later in the file throws after the
/// rows before it were given). Returns the number of samples.
std::size_t read_samples_csv(const std::filesystem::path& file,
                             const std::function<void(const alignment::ImuSample&)>& on_sample);

}  // namespace devices::recording
