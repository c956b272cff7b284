// The soak: benchd against bench devsim through a long campaign at a high time scale, with faults
// injected at random (chambers, turntables and relays that stop answering, IMU frames lost, an
// IMU gone silent). Not part of the CI run (docs/daemon.md "Soak"); run it as
//   BENCH_SOAK_HOURS=8 build/release/bin/benchd_soak_tests
// It prints the simulated hours, the faults injected, the trials repeated and the suspensions,
// checks that every trial is stored exactly once, and prints benchd's memory at start and end.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include "tests/bench/daemon_fixture.hpp"

namespace {

using namespace daemon_test;

double env_number(const char* name, double fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? std::stod(value) : fallback;
}

// benchd's resident memory [kB] (VmRSS in /proc/PID/status).
long resident_kb(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = 0;
  while (status >> key) {
    if (key == "VmRSS:") {
      status >> value;
      return value;
    }
    status.ignore(1 << 12, '\n');
  }
  return -1;
}

class BenchdSoak : public BenchdFixture {
 protected:
  BenchdSoak() : BenchdFixture(env_number("BENCH_SOAK_SCALE", 100.0)) {}
};

TEST_F(BenchdSoak, RunsALongCampaignThroughRandomFaultsAndLosesNothing) {
  const double hours = env_number("BENCH_SOAK_HOURS", 4.0);
  // A warm trial takes about 195 s of bench time (restart, preheat, window, moves).
  const int positions = 8;
  const int repeats =
      std::max(1, static_cast<int>(std::lround(hours * 3600.0 / 195.0 / positions)));
  const fs::path campaign = dir_ / "soak.yaml";
  test_text::write_text(campaign,
                        "name: soak\nsteps:\n  - kind: series\n    name: warm\n"
                        "    start: warm\n    positions: [{outer_deg: 0}, {outer_deg: 45}, "
                        "{outer_deg: 90}, {outer_deg: 135}, {outer_deg: 180}, "
                        "{outer_deg: 225}, {outer_deg: 270}, {outer_deg: 315}]\n"
                        "    repeats: " +
                            std::to_string(repeats) +
                            "\n    align: {duration_s: 60, coarse_s: 20}\n"
                            "    compensation: [none]\n    preheat_s: 60\n");
  start_devsim();
  start_benchd(devsim_daemon_config());
  const json submitted = call(submit_request(campaign.string()));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  wait_status([](const json& s) { return s["state"] == "running"; }, 60s);
  const long rss_start = resident_kb(benchd_->pid());

  // Faults at random instants (mean 15 min of bench time apart), each lasting 30..180 s.
  std::mt19937_64 rng(static_cast<std::uint64_t>(env_number("BENCH_SOAK_SEED", 1.0)));
  std::exponential_distribution<double> gap_s(1.0 / 900.0);
  std::uniform_real_distribution<double> length_s(30.0, 180.0);
  std::uniform_int_distribution<int> kind(0, 4);
  const char* names[] = {"chamber silent", "turntable silent", "relay silent", "IMU frames lost",
                         "IMU silent"};
  int injected[5] = {0, 0, 0, 0, 0};
  const auto real = [this](double bench_s) {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::duration<double>(bench_s / time_scale_));
  };
  json entry;
  for (;;) {
    std::this_thread::sleep_for(real(gap_s(rng)));
    const json list = call({{"call", "list"}});
    if (list["queue"][0]["state"] == "finished") break;
    const int k = kind(rng);
    const double length = length_s(rng);
    ++injected[k];
    if (k <= 2) {
      const std::string device = k == 0 ? "chamber" : k == 1 ? "turntable" : "power";
      modbus_fault(device, fault_silent);
      std::this_thread::sleep_for(real(length));
      modbus_fault(device, 0);
    } else if (k == 3) {
      devsim_->write_line("imu-drop 0.01");
      std::this_thread::sleep_for(real(length));
      devsim_->write_line("imu-clear");
    } else {
      devsim_->write_line("imu-silent " + std::to_string(length));
    }
  }
  entry = wait_finished(submitted["queue_id"], 600s);
  const long rss_end = resident_kb(benchd_->pid());
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  EXPECT_EQ(results["state"], "complete") << results["message"];
  const std::size_t trials = static_cast<std::size_t>(positions * repeats);
  expect_every_trial_once(results, trials);
  int repeated = 0;
  int suspensions = 0;
  for (const json& e : results["events"]) {
    const std::string message = e["message"];
    repeated += e["kind"] == "trial" && message.find("repeated") != std::string::npos ? 1 : 0;
    suspensions += e["kind"] == "suspend" ? 1 : 0;
  }
  std::cout << "soak: " << results["bench_duration_s"].get<double>() / 3600.0
            << " simulated hours in " << results["wall_duration_s"].get<double>() / 60.0 << " min; "
            << trials << " trials planned, " << results["trials"].size()
            << " stored\nfaults injected:";
  for (int k = 0; k < 5; ++k)
    std::cout << ' ' << names[k] << ' ' << injected[k] << ';';
  std::cout << "\nsuspensions " << suspensions << ", trials repeated for lost data " << repeated
            << "\nbenchd memory (VmRSS): " << rss_start << " kB at start, " << rss_end
            << " kB at the end\n";
}

}  // namespace
