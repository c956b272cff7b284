#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace bench::daemon {

/// Runs a lab's notification command (`/bin/sh -c COMMAND`) with extra environment variables,
/// its standard streams on /dev/null and no other descriptor of benchd's, and waits for it,
/// killing it after `timeout`. \return its exit status, 128 + signal when
/// killed, or -1 when it could not be started.
int run_notification(const std::string& command,
                     const std::vector<std::pair<std::string, std::string>>& environment,
                     std::chrono::seconds timeout);

}  // namespace bench::daemon
