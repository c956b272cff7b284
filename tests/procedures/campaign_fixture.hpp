// Running campaigns in the tests: on the simulated bench in this process (the same assembly
// as `bench run`), in a fresh directory per test.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <unistd.h>

#include "bench/bench_devices.hpp"
#include "bench/bench_setup.hpp"
#include "bench/campaign_session.hpp"
#include "devices/config/bench_config.hpp"
#include "procedures/campaign.hpp"
#include "procedures/runner.hpp"
#include "procedures/store.hpp"
#include "tests/text.hpp"

namespace campaign_test {

namespace fs = std::filesystem;

/// A file of the source tree.
inline fs::path source(const std::string& relative) {
  return fs::path(BENCH_SOURCE_DIR) / relative;
}

/// The shipped simulated bench, configs/bench.sim.yaml.
inline devices::config::BenchConfig sim_bench() {
  return devices::config::load_bench_config(source("configs/bench.sim.yaml"));
}

/// A directory of its own for one test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() /
            ("campaign-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const noexcept { return path_; }

 private:
  fs::path path_;
};

using test_text::read_text;

/// Runs (or resumes) a campaign on the simulated bench in this process, as `bench run` does
/// (bench::CampaignSession), with its store and recordings in `dir`; returns the campaign id.
/// `imu_rate_hz` replaces the shipped config's 200 Hz where a test needs every step but not the
/// paper's data rate; `simulation` replaces its simulation section.
inline std::int64_t run_in_process(
    const fs::path& campaign, const fs::path& dir, double time_scale = 0.0,
    double imu_rate_hz = 200.0,
    const std::optional<devices::config::SimulationConfig>& simulation = std::nullopt) {
  devices::config::BenchConfig config = sim_bench();
  config.imu.rate_hz = imu_rate_hz;
  if (simulation) config.simulation = simulation;
  const bench::SessionBench bench = bench::session_bench(std::move(config));
  procedures::Campaign c = procedures::load_campaign(campaign, bench.setup);
  fs::create_directories(dir);
  procedures::Store store(dir / "bench.sqlite");
  bench::CampaignSession session(bench, time_scale);
  return session.start(store, std::move(c), dir, {}).run();
}

}  // namespace campaign_test
