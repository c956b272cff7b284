#pragma once

#include <cstdint>
#include <string>

#include "bench/daemon/daemon_config.hpp"

namespace bench::daemon {

/// What the daemon is working on, stamped on every log line as "c12 s3 t5" (campaign id, step
/// number, trial or record number; "-" for none). Set by the campaign's thread, read by any.
void set_log_ids(std::int64_t campaign, std::int64_t step, std::int64_t trial) noexcept;
/// The ids as stamped: "c12 s3 t5".
std::string log_ids();

/// Makes spdlog's default logger write to standard error and to a rotating file, every line with
/// its time, level and ids. \throws spdlog::spdlog_ex when the file cannot be opened.
void start_logging(const LogConfig& config);

}  // namespace bench::daemon
