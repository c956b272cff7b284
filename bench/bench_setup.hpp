#pragma once

#include "devices/config/bench_config.hpp"
#include "procedures/bench_setup.hpp"

namespace bench {

/// What procedures/ and reports/ see of a bench config: its site, which devices it has, its
/// limits, its IMU in plain numbers and its source texts (procedures/bench_setup.hpp).
procedures::BenchSetup bench_setup(const devices::config::BenchConfig& config);

}  // namespace bench
