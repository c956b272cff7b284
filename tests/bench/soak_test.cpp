// The soaks: benchd against bench devsim through a long campaign at a high time scale. Not part
// of the CI run (docs/daemon.md "Tests and soak"); run them as
//   BENCH_SOAK_HOURS=8 build/release/bin/benchd_soak_tests --gtest_filter='*RandomFaults*'
//   build/release/bin/benchd_soak_tests --gtest_filter='*ManyClients*'
// The first injects faults at random (chambers, turntables and relays that stop answering, IMU
// frames lost, an IMU gone silent); it prints the simulated hours, the faults injected, the
// trials repeated and the suspensions, checks that every trial is stored exactly once, and
// prints benchd's memory at start and end. The second holds 500 idle and 50 busy API clients on
// benchd through a campaign and prints the status latency and benchd's memory.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <mutex>
#include <numeric>
#include <random>
#include <string>
#include <thread>
#include <vector>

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
  start_benchd(devsim_daemon_config(), true);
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

// The given quantile of `values` (sorted in place), by the nearest rank.
double quantile(std::vector<double>& values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

// 500 API clients that hold their connections and send nothing, and 50 that send requests
// without pause (status mostly; list, results and a refused one too), over TCP on loopback and
// the Unix socket, through a whole campaign: the campaign completes, every request is answered,
// status answers within 100 ms at the 99th percentile, and benchd's memory stays flat. The
// clients are bounded in number; the soak ends with the campaign, or fails after 15 minutes.
TEST_F(BenchdSoak, ServesManyClientsThroughACampaign) {
  const auto idle_count = static_cast<std::size_t>(env_number("BENCH_SOAK_IDLE", 500.0));
  const auto busy_count = static_cast<std::size_t>(env_number("BENCH_SOAK_BUSY", 50.0));
  // About 2 s of wall time a warm trial at the default scale 100 (195 s of bench time).
  const int trials = static_cast<int>(env_number("BENCH_SOAK_TRIALS", 40.0));
  const fs::path campaign = dir_ / "clients.yaml";
  test_text::write_text(campaign,
                        "name: clients\nsteps:\n  - kind: series\n    name: warm\n"
                        "    start: warm\n    position: {outer_deg: 0}\n    repeats: " +
                            std::to_string(trials) +
                            "\n    align: {duration_s: 60, coarse_s: 20}\n"
                            "    compensation: [none]\n    preheat_s: 60\n");
  const std::string token = "soak-token-0123456789";
  start_devsim();
  // Above the default cap of 256: every client, and the probe's connection, must be admitted,
  // though all are one peer (this user on the socket, 127.0.0.1 over TCP). The idle clients stay
  // for the whole soak, so the idle timeout is longer than the soak. The reserved places are the
  // socket's alone, so the cap is beyond the clients by those too.
  const std::size_t reserved = 16;
  const std::size_t cap = idle_count + busy_count + 8 + reserved;
  const fs::path config = daemon_config(
      devsim_bench().string(),
      "time_scale: " + std::to_string(time_scale_) +
          "\nsuspend: {clear_s: 20, probe_s: 2}\nmax_connections: " + std::to_string(cap) +
          "\nmax_connections_per_peer: " + std::to_string(cap) +
          "\nreserved_connections: " + std::to_string(reserved) +
          "\nidle_timeout_s: 3600\n"
          "tcp: {address: 127.0.0.1, port: 0, token: " +
          token + "}\n");
  start_benchd(config, true);
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  const std::string port = tcp->substr(tcp->rfind(':') + 1);

  std::vector<RawClient> idle;
  for (std::size_t i = 0; i < idle_count; ++i) {
    idle.emplace_back(address_.socket, i % 2 == 0 ? port : "");
    ASSERT_TRUE(idle.back().connected()) << "idle client " << i;
  }
  const json submitted = call(submit_request(campaign.string()));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  const json running = wait_status(
      [](const json& s) { return s["state"] == "running" && s["campaign_id"].is_number(); }, 60s);
  const std::int64_t campaign_id = running["campaign_id"];

  std::atomic<bool> done{false};
  std::mutex mutex;  // the three below
  std::vector<double> status_ms;
  std::size_t requests = 0;
  std::vector<std::string> faults;
  std::vector<std::thread> busy;
  for (std::size_t i = 0; i < busy_count; ++i) {
    busy.emplace_back([&, i] {
      RawClient client(address_.socket, i % 2 == 0 ? port : "");
      std::vector<double> mine;
      std::size_t sent = 0;
      std::vector<std::string> wrong;
      const json calls[] = {{{"call", "status"}},
                            {{"call", "status"}},
                            {{"call", "status"}},
                            {{"call", "list"}},
                            {{"call", "results"}, {"campaign_id", campaign_id}},
                            {{"call", "launch"}}};
      for (std::size_t n = 0; !done && wrong.size() < 10; ++n) {
        json request = calls[(n + i) % std::size(calls)];
        if (i % 2 == 0) request["token"] = token;
        const auto asked = std::chrono::steady_clock::now();
        const json reply = client.request(request, 10s);
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - asked)
                .count();
        ++sent;
        const bool refused_on_purpose = request["call"] == "launch";
        if (reply.is_null() || reply["ok"] != !refused_on_purpose) {
          wrong.push_back(request.dump() + " -> " + (reply.is_null() ? "no reply" : reply.dump()));
          if (reply.is_null()) break;  // the connection is gone
        }
        if (request["call"] == "status") mine.push_back(ms);
      }
      const std::lock_guard lock(mutex);
      status_ms.insert(status_ms.end(), mine.begin(), mine.end());
      requests += sent;
      faults.insert(faults.end(), wrong.begin(), wrong.end());
    });
  }
  // The probe: a new connection a call, as `bench status` makes; and benchd's memory.
  std::vector<double> probe_ms;
  std::vector<long> rss;
  const auto began = std::chrono::steady_clock::now();
  json entry;
  while (std::chrono::steady_clock::now() - began < 15min) {
    const auto asked = std::chrono::steady_clock::now();
    const json s = call({{"call", "status"}});
    probe_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - asked)
            .count());
    rss.push_back(resident_kb(benchd_->pid()));
    const json list = call({{"call", "list"}});
    if (list["queue"][0]["state"] == "finished") {
      entry = list["queue"][0];
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  done = true;
  for (std::thread& t : busy)
    t.join();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  ASSERT_TRUE(entry.is_object()) << "the campaign did not finish in 15 min";
  EXPECT_EQ(entry["outcome"], "complete") << entry.dump();
  const json results = call({{"call", "results"}, {"campaign_id", campaign_id}});
  expect_every_trial_once(results, static_cast<std::size_t>(trials));
  EXPECT_TRUE(faults.empty()) << faults.size() << " requests went wrong, the first: "
                              << (faults.empty() ? "" : faults.front());
  // Every idle client still holds its connection: it answers a request now.
  std::size_t idle_served = 0;
  for (std::size_t i = 0; i < idle.size(); ++i) {
    json request = {{"call", "status"}};
    if (i % 2 == 0) request["token"] = token;
    idle_served += idle[i].request(request, 10s).value("ok", false) ? 1 : 0;
  }
  EXPECT_EQ(idle_served, idle.size());

  // Flat memory: the first and last quarter's mean resident size. Each connection holds at most
  // one request and its 4 KiB read buffer (550 x 4 KiB = 2.2 MB, all there from the start), so
  // the soak's tens of thousands of requests must not add more than a few MB; a leak of one
  // reply a request (1-3 kB) would add tens of MB.
  ASSERT_GE(rss.size(), 8U) << "too short a soak to judge the memory";
  const std::size_t quarter = rss.size() / 4;
  const double first = std::accumulate(rss.begin(), rss.begin() + static_cast<long>(quarter), 0.0) /
                       static_cast<double>(quarter);
  const double last = std::accumulate(rss.end() - static_cast<long>(quarter), rss.end(), 0.0) /
                      static_cast<double>(quarter);
  EXPECT_LT(last - first, 8.0 * 1024.0)
      << "benchd grew from " << first << " kB to " << last << " kB";

  const std::size_t status_count = status_ms.size();
  const double p50 = quantile(status_ms, 0.50);
  const double p99 = quantile(status_ms, 0.99);
  const double worst = status_ms.empty() ? std::nan("") : status_ms.back();
  const double probe_p50 = quantile(probe_ms, 0.50);
  const double probe_p99 = quantile(probe_ms, 0.99);
  // The criterion: status within 100 ms at the 99th percentile, as the busy clients see it (the
  // daemon's answer under their load). The probe's time adds a connection's set-up and its
  // thread's turn among the 50 busy ones in this process on a shared machine; it must show no
  // stall of the event loop (which would take seconds: a blocked submission, a full pipe).
  EXPECT_LT(p99, 100.0);
  EXPECT_LT(probe_p99, 500.0);
  std::cout << "soak: " << idle_count << " idle and " << busy_count << " busy clients through "
            << trials << " trials (" << results["bench_duration_s"].get<double>() / 3600.0
            << " simulated hours) in " << wall_s << " s: " << entry["outcome"].get<std::string>()
            << "\n"
            << requests << " requests from the busy clients (" << requests / wall_s
            << " a second), " << faults.size() << " went wrong; " << idle_served << " of "
            << idle.size() << " idle clients still served at the end\nstatus latency [ms], busy "
            << "clients (" << status_count << "): p50 " << p50 << ", p99 " << p99 << ", max "
            << worst << "; a new connection a call (" << probe_ms.size() << "): p50 " << probe_p50
            << ", p99 " << probe_p99 << "\nbenchd memory (VmRSS): " << rss.front()
            << " kB at start, " << rss.back() << " kB at the end, " << first << " -> " << last
            << " kB first to last quarter, peak " << *std::max_element(rss.begin(), rss.end())
            << " kB\n";
}

// One peer floods benchd: a local account outside its group, over the loopback TCP listener
// without the token, opens connections as fast as it is let and holds every one it gets, through
// a whole campaign. `bench status` (a new process and connection each time, over the Unix socket)
// and the web console on the socket answer throughout: the peer gets max_connections_per_peer of
// TCP's share, and the reserved places are the socket's. The campaign completes with every
// trial once. Prints what the flood held and was refused and how fast status answered.
TEST_F(BenchdSoak, ServesStatusAndTheConsoleThroughAOnePeerFlood) {
  const int trials = static_cast<int>(env_number("BENCH_SOAK_TRIALS", 10.0));
  const fs::path campaign = dir_ / "flood.yaml";
  test_text::write_text(campaign,
                        "name: flood\nsteps:\n  - kind: series\n    name: warm\n"
                        "    start: warm\n    position: {outer_deg: 0}\n    repeats: " +
                            std::to_string(trials) +
                            "\n    align: {duration_s: 60, coarse_s: 20}\n"
                            "    compensation: [none]\n    preheat_s: 60\n");
  start_devsim();
  // The default limits; the flood's connections are kept for the whole soak.
  const fs::path config =
      daemon_config(devsim_bench().string(),
                    "time_scale: " + std::to_string(time_scale_) +
                        "\nsuspend: {clear_s: 20, probe_s: 2}\nidle_timeout_s: 3600\n"
                        "tcp: {address: 127.0.0.1, port: 0, token: soak-token-0123456789}\n");
  start_benchd(config, true);
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  const std::string port = tcp->substr(tcp->rfind(':') + 1);
  // The console's tokens, in a file of the user's only, as bench web keeps those it makes.
  const fs::path tokens = dir_ / "web-tokens.yaml";
  test_text::write_text(tokens,
                        "viewer_token: soak-viewer-0123456789\n"
                        "operator_token: soak-operator-0123456789\n");
  fs::permissions(tokens, fs::perms::owner_read | fs::perms::owner_write);
  test_process::Child web({BENCH_EXECUTABLE, "web", "--listen", "127.0.0.1:0", "--daemon",
                           address_.socket, "--token-file", tokens.string()});
  const std::optional<std::string> web_line = web.read_line(20s);
  ASSERT_TRUE(web_line && web_line->starts_with("web ")) << web_line.value_or("no line");
  const std::string web_port = web_line->substr(web_line->rfind(':') + 1);

  std::atomic<bool> done{false};
  std::atomic<std::size_t> held_count{0};
  std::atomic<std::size_t> refused{0};
  std::thread flood([&] {
    std::vector<RawClient> held;
    while (!done) {
      RawClient c("", port);
      const json r = c.request({{"call", "status"}}, 5s);
      if (r.value("error", "").find("needs the daemon's token") != std::string::npos) {
        held.push_back(std::move(c));
        held_count = held.size();
      } else {
        ++refused;
        // Refused: tried again at once, a few hundred times a second.
        std::this_thread::sleep_for(2ms);
      }
    }
  });
  // The console's view of the bench: reachable, as benchd answered its last status.
  std::string console_fault;  // the first reply without benchd
  const auto console_reachable = [&] {
    RawClient c("", web_port);
    c.send(
        "GET /api/state?bench=0 HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n"
        "Authorization: Bearer soak-viewer-0123456789\r\n\r\n");
    const std::string reply = c.rest(10s);
    const bool reachable = reply.find("\"reachable\":true") != std::string::npos;
    if (!reachable && console_fault.empty()) console_fault = reply.substr(0, 2000);
    return reachable;
  };

  const json submitted = call(submit_request(campaign.string()));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  std::vector<double> status_ms;
  std::size_t status_failed = 0;
  std::size_t console_failed = 0;
  std::size_t console_asked = 0;
  json entry;
  const auto began = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - began < 15min) {
    const auto asked = std::chrono::steady_clock::now();
    const test_process::RunResult status =
        test_process::run({BENCH_EXECUTABLE, "status", "--socket", address_.socket});
    status_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - asked)
            .count());
    status_failed += status.exit_code == 0 ? 0 : 1;
    // The console polls benchd twice a second; once the flood has filled its share, every
    // answer it gives must have come through.
    if (held_count > 0) {
      ++console_asked;
      console_failed += console_reachable() ? 0 : 1;
    }
    const json list = call({{"call", "list"}});
    if (list["queue"][0]["state"] == "finished") {
      entry = list["queue"][0];
      break;
    }
    std::this_thread::sleep_for(200ms);
  }
  done = true;
  flood.join();
  ASSERT_TRUE(entry.is_object()) << "the campaign did not finish in 15 min";
  EXPECT_EQ(entry["outcome"], "complete") << entry.dump();
  expect_every_trial_once(call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}}),
                          static_cast<std::size_t>(trials));
  EXPECT_EQ(status_failed, 0U);
  EXPECT_GT(console_asked, 0U);
  EXPECT_EQ(console_failed, 0U) << console_fault;
  // The default max_connections_per_peer.
  EXPECT_EQ(held_count, 200U);
  EXPECT_GT(refused, 0U);
  const std::size_t asked = status_ms.size();
  std::cout << "soak: one peer held " << held_count << " connections and was refused " << refused
            << " more; bench status " << asked << " times, " << status_failed << " failed (p50 "
            << quantile(status_ms, 0.5) << " ms, p99 " << quantile(status_ms, 0.99)
            << " ms); the console " << console_asked << " times, " << console_failed
            << " without benchd; " << trials << " trials, " << entry["outcome"].get<std::string>()
            << "\n";
}

}  // namespace
