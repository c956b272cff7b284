// benchd as a process, as a lab runs it: against `bench devsim` (another process) over loopback
// Modbus TCP and socketcand at accelerated time, or against its in-process simulation, steered
// through its control API and `bench submit`.
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

#include "bench/daemon/queue.hpp"
#include "devices/text.hpp"
#include "procedures/store.hpp"
#include "tests/bench/daemon_fixture.hpp"

namespace {

using namespace daemon_test;
using testing::HasSubstr;

// devsim and benchd run at 50 times real time (the fixture's default): the 3-trial campaign,
// about 840 s of bench time, takes about 17 s.
const std::string campaign = source_dir + "/tests/bench/campaigns/daemon-warm.yaml";

using Benchd = BenchdFixture;

// The daemon adds nothing to the results: on the in-process simulation (its virtual clock makes
// every run of the same seed identical) a campaign submitted with `bench submit` gives exactly
// the headings `bench run` gives, and the notification command hears of its end, with nothing
// of benchd's but its environment (its standard streams /dev/null, none of benchd's log, store,
// sockets or pipes). A second submission cancelled (`bench cancel`) while the first runs never
// starts.
TEST_F(Benchd, SubmittedCampaignGivesTheResultsOfBenchRun) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml",
                             "notify: env | grep BENCH_ > " + (dir_ / "notified").string() +
                                 "; ls -l /proc/$$/fd > " + (dir_ / "descriptors").string() +
                                 "\n"));
  const test_process::RunResult submitted =
      test_process::run({BENCH_EXECUTABLE, "submit", "--socket", address_.socket, campaign});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  EXPECT_THAT(submitted.out, HasSubstr("queued daemon-warm as entry 1"));
  // Queued behind the first, which runs for longer than the two calls take (half a second on
  // the in-process simulation, more under a sanitizer).
  const json second = call(submit_request(campaign));
  ASSERT_EQ(second["queue_id"], 2) << second.dump();
  const test_process::RunResult cancelled =
      test_process::run({BENCH_EXECUTABLE, "cancel", "--socket", address_.socket, "2"});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_EQ(cancelled.out, "cancelled entry 2\n");
  const json entry = wait_finished(1, 120s);
  EXPECT_EQ(entry["outcome"], "complete");
  const json queue = call({{"call", "list"}})["queue"];
  ASSERT_EQ(queue.size(), 2U) << queue.dump();
  EXPECT_EQ(queue[1]["state"], "finished");
  EXPECT_EQ(queue[1]["message"], "cancelled through the API");
  EXPECT_EQ(queue[1]["campaign_id"], nullptr) << "a cancelled entry never starts a campaign";
  EXPECT_FALSE(queue[1].contains("outcome"));
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
  const json daemon = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  ASSERT_TRUE(daemon["ok"]) << daemon.dump();
  EXPECT_EQ(daemon["state"], "complete");
  // Stored with the campaign by the benchd that ran it.
  const std::string printed = test_process::run({BENCHD_EXECUTABLE, "--version"}).out;
  EXPECT_EQ("benchd " + daemon["software_version"].get<std::string>() + "\n", printed);
  expect_every_trial_once(daemon, 3);
  EXPECT_TRUE(fs::exists(daemon["report"].get<std::string>()));

  const test_process::RunResult run = test_process::run(
      {BENCH_EXECUTABLE, "run", campaign, "--bench", source_dir + "/configs/bench.sim.yaml",
       "--out", (dir_ / "run").string(), "--json"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const procedures::Store store(dir_ / "run" / "bench.sqlite");
  const std::vector<procedures::TrialRecord> trials = store.trials(1);
  ASSERT_EQ(trials.size(), daemon["trials"].size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const json& d = daemon["trials"][i];
    EXPECT_EQ(d["truth_heading_deg"].get<double>(), trials[i].truth_heading_deg);
    EXPECT_EQ(d["samples"].get<std::uint64_t>(), trials[i].samples);
    ASSERT_EQ(d["alignments"].size(), trials[i].alignments.size());
    EXPECT_EQ(d["alignments"][0]["heading_error_deg"].get<double>(),
              trials[i].alignments[0].heading_error_deg)
        << "trial " << i;
  }

  const std::string notified = wait_text(dir_ / "notified", 60s);
  EXPECT_THAT(notified, HasSubstr("BENCH_OUTCOME=complete"));
  EXPECT_THAT(notified, HasSubstr("BENCH_CAMPAIGN_ID=" + entry["campaign_id"].dump()));
  EXPECT_THAT(notified, HasSubstr("BENCH_REPORT=" + daemon["report"].get<std::string>()));
  // The command's descriptors (ls -l lists them as "N -> TARGET"; the shell may run ls in its
  // own process, which then holds the file it writes): /dev/null, and nothing else of benchd's.
  const std::string descriptors = test_text::read_text(dir_ / "descriptors");
  std::vector<std::string> targets;
  for (std::string_view rest = descriptors; const auto line = devices::take_line(rest);) {
    if (const auto arrow = line->find(" -> "); arrow != std::string_view::npos) {
      targets.emplace_back(line->substr(arrow + 4));
    }
  }
  EXPECT_GE(targets.size(), 3U) << descriptors;
  EXPECT_EQ(targets.front(), "/dev/null") << descriptors;
  EXPECT_THAT(targets, testing::Each(testing::AnyOf("/dev/null", (dir_ / "descriptors").string())))
      << descriptors;
}

// A campaign whose report is being written when benchd is killed (-9) is never run again: its
// entry was closed against it before the report, and status and list say `reporting`
// meanwhile; the restarted daemon writes the missing report and notifies once, with the trials
// of the one run. BENCHD_HOLD_REPORT holds each report while its file exists.
TEST_F(Benchd, ARestartWritesTheReportOfACampaignKilledWhileReportingAndRunsItNoMore) {
  const fs::path hold = dir_ / "hold-report";
  test_text::write_text(hold, "");
  const fs::path config =
      daemon_config(source_dir + "/configs/bench.sim.yaml",
                    "notify: env | grep BENCH_OUTCOME >> " + (dir_ / "notified").string() + "\n");
  start_benchd(config, false, {"BENCHD_HOLD_REPORT=" + hold.string()});
  const json submitted = call(submit_request(campaign));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  const json reporting = wait_status([](const json& s) { return s["state"] == "reporting"; }, 120s);
  ASSERT_EQ(reporting["state"], "reporting");
  EXPECT_EQ(reporting["queue_id"], submitted["queue_id"]);
  EXPECT_EQ(reporting["outcome"], "complete");
  const std::int64_t id = reporting["campaign_id"];
  const test_process::RunResult shown =
      test_process::run({BENCH_EXECUTABLE, "status", "--socket", address_.socket});
  EXPECT_EQ(shown.out,
            "campaign daemon-warm (id " + std::to_string(id) + "): complete; writing its report\n");
  const json queue = call({{"call", "list"}})["queue"];
  ASSERT_EQ(queue.size(), 1U);
  EXPECT_EQ(queue[0]["state"], "reporting");
  EXPECT_EQ(queue[0]["outcome"], "complete");
  EXPECT_EQ(call({{"call", "cancel"}, {"queue_id", submitted["queue_id"]}})["error"],
            "entry 1 has ended; its report is being written");
  const fs::path report = dir_ / "data" / "reports" / ("c" + std::to_string(id)) / "report.html";
  EXPECT_FALSE(fs::exists(report));
  EXPECT_EQ(benchd_->finish(SIGKILL).exit_code, 128 + SIGKILL);

  start_benchd(config);
  const json entry = wait_finished(submitted["queue_id"], 120s);
  EXPECT_EQ(entry["outcome"], "complete");
  EXPECT_EQ(entry["campaign_id"], id);
  EXPECT_TRUE(fs::exists(report));
  const json results = call({{"call", "results"}, {"campaign_id", id}});
  expect_every_trial_once(results, 3);
  EXPECT_EQ(find_event(results, "campaign", "resumed"), -1) << results["events"].dump(1);
  const int started = find_event(results, "campaign", "started on");
  ASSERT_GE(started, 0);
  EXPECT_EQ(find_event(results, "campaign", "started on", started + 1), -1);
  EXPECT_FALSE(call({{"call", "results"}, {"campaign_id", id + 1}})["ok"]) << "run again";
  EXPECT_EQ(wait_text(dir_ / "notified", 60s), "BENCH_OUTCOME=complete\n");
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// An entry that cannot be loaded, or that took benchd down at each of its last starts (as a
// campaign that crashes the worker's loader does; here its count of starts, which benchd
// commits before each start, says so), is ended with the reason instead of being started again
// for ever, and the queue goes on with the next entry.
TEST_F(Benchd, EndsAnEntryThatCannotBeLoadedOrTookBenchdDownAtItsLastStarts) {
  const std::string texts = submit_request(campaign)["files"].dump();
  fs::create_directories(dir_ / "data");
  {
    procedures::Store store(dir_ / "data" / "bench.sqlite");
    bench::daemon::Queue queue(store);
    // Texts without the campaign file: it cannot be loaded.
    queue.enqueue(campaign, json{{"/elsewhere.yaml", "name: x\n"}}.dump(), "daemon-warm");
    const std::int64_t crashed = queue.enqueue(campaign, texts, "daemon-warm");
    queue.set_state(crashed, bench::daemon::QueueState::running, 0, "");
    for (std::int64_t i = 0; i < bench::daemon::max_entry_starts; ++i)
      queue.count_start(crashed);
    queue.enqueue(campaign, texts, "daemon-warm");
  }
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  const json last = wait_finished(3, 120s);
  EXPECT_EQ(last["outcome"], "complete");
  const json queue = call({{"call", "list"}})["queue"];
  ASSERT_EQ(queue.size(), 3U);
  EXPECT_EQ(queue[0]["state"], "finished");
  EXPECT_THAT(queue[0]["message"].get<std::string>(), HasSubstr(campaign + ": was not sent"));
  EXPECT_EQ(queue[1]["state"], "finished");
  EXPECT_EQ(queue[1]["message"],
            "benchd stopped at each of its last 3 starts of this entry before its campaign ran; "
            "not started again");
  EXPECT_EQ(queue[1]["campaign_id"], nullptr);
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// A bench that cannot be opened (its devices are down) holds the first entry `starting`: it can
// be cancelled while it waits, the next one then waits, and abort ends that one. A finished
// entry keeps no texts (its campaign's record would keep them), and the listings read none.
TEST_F(Benchd, CancelsOrAbortsAnEntryWaitingForItsBenchAndKeepsNoTextsOfFinishedOnes) {
  start_devsim();
  const fs::path config = devsim_daemon_config();
  devsim_.reset();  // the bench's devices are gone
  start_benchd(config);
  // Large texts: the campaign with a long comment.
  const fs::path big = dir_ / "big.yaml";
  test_text::write_text(big,
                        test_text::read_text(campaign) + "# " + std::string(500000, 'x') + "\n");
  const json first = call(submit_request(big.string()));
  const json second = call(submit_request(big.string()));
  ASSERT_TRUE(first["ok"]) << first.dump();
  ASSERT_TRUE(second["ok"]) << second.dump();
  const auto waiting_for = [](const json& entry) {
    return [id = entry["queue_id"]](const json& s) {
      return s["state"] == "starting" && s["queue_id"] == id;
    };
  };
  const json waiting = wait_status(waiting_for(first), 60s);
  EXPECT_EQ(waiting["message"], "waiting for the bench");
  EXPECT_EQ(call({{"call", "cancel"}, {"queue_id", first["queue_id"]}})["cancelled"],
            first["queue_id"]);
  wait_status(waiting_for(second), 60s);
  ASSERT_TRUE(call({{"call", "abort"}})["ok"]);
  const json aborted = wait_finished(second["queue_id"], 60s);
  EXPECT_EQ(aborted["message"], "aborted by the operator while waiting for the bench");
  EXPECT_EQ(aborted["campaign_id"], nullptr);
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
  const json listed = call({{"call", "list"}});
  EXPECT_EQ(listed["queue"][0]["message"], "cancelled through the API");
  EXPECT_FALSE(listed.dump().find("xxxxxxxx") != std::string::npos);
  procedures::Store store(dir_ / "data" / "bench.sqlite");
  const bench::daemon::Queue queue(store);
  EXPECT_EQ(queue.text(first["queue_id"]), "");
  EXPECT_EQ(queue.text(second["queue_id"]), "");
  for (const bench::daemon::QueueEntry& e : queue.entries())
    EXPECT_EQ(e.text, "") << "a listing reads no texts";
}

// The chamber stops answering in the middle of a trial: the campaign suspends with the bench
// made safe (servos off), resumes by itself once the chamber has answered for clear_s, repeats
// the trial, and ends with every trial once; the events and the report say what happened.
TEST_F(Benchd, RidesThroughAChamberThatStopsAnswering) {
  start_devsim();
  start_benchd(devsim_daemon_config());
  const json submitted = call(submit_request(campaign));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  wait_status([](const json& s) { return at_trial(s, 1); }, 60s);
  modbus_fault("chamber", fault_silent);
  const json suspended = wait_status([](const json& s) { return s["state"] == "suspended"; }, 60s);
  EXPECT_THAT(suspended["suspension"]["cause"].get<std::string>(), HasSubstr("chamber"));
  expect_stopped(suspended);
  std::this_thread::sleep_for(2s);  // 100 s of bench time without a chamber
  EXPECT_EQ(call({{"call", "status"}})["state"], "suspended");
  modbus_fault("chamber", 0);

  const json entry = wait_finished(submitted["queue_id"], 120s);
  EXPECT_EQ(entry["outcome"], "complete");
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  expect_every_trial_once(results, 3);
  const int error = find_event(results, "trial", "ERROR: warm trial 2 of 3 interrupted: chamber");
  ASSERT_GE(error, 0) << results["events"].dump(1);
  const int suspend = find_event(results, "suspend", "made safe", error);
  ASSERT_GT(suspend, error);
  const int resume = find_event(results, "resume", "repeating warm trial 2 of 3", suspend);
  ASSERT_GT(resume, suspend);
  // Suspended at least as long as the chamber was silent plus the clear time.
  EXPECT_GT(results["events"][resume]["bench_time_s"].get<double>() -
                results["events"][suspend]["bench_time_s"].get<double>(),
            20.0 + 50.0);
  const std::string report = test_text::read_text(
      fs::path(results["report"].get<std::string>()).parent_path() / "report.md");
  EXPECT_THAT(report, HasSubstr("Interruptions: 1 suspended for a device fault, 0 paused"));
  EXPECT_THAT(report, HasSubstr("| suspend |"));
  EXPECT_THAT(report, HasSubstr("| resume |"));
}

// IMU frames lost beyond the limit (none allowed here): the trial is repeated, never reported.
TEST_F(Benchd, RepeatsATrialWhoseImuFramesWereLost) {
  start_devsim();
  start_benchd(devsim_daemon_config());
  const json submitted = call(submit_request(campaign));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  const json s = wait_status([](const json& st) { return at_trial(st, 1); }, 60s);
  devsim_->write_line("imu-drop 0.05");
  // Until the first repeat: then the link is clean again for the next attempt.
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  json results;
  while (std::chrono::steady_clock::now() < deadline) {
    results = call({{"call", "results"}, {"campaign_id", s["campaign_id"]}});
    if (find_event(results, "trial", "repeated: the window lost") >= 0) break;
    std::this_thread::sleep_for(20ms);
  }
  devsim_->write_line("imu-clear");
  ASSERT_GE(find_event(results, "trial", "repeated: the window lost"), 0)
      << results["events"].dump(1);

  const json entry = wait_finished(submitted["queue_id"], 120s);
  EXPECT_EQ(entry["outcome"], "complete");
  expect_every_trial_once(call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}}), 3);
}

// kill -9 in the middle of the campaign, then a restart: it resumes on its own (the socket the
// crash left behind is replaced), and the store ends with every trial once.
TEST_F(Benchd, ResumesAfterKill9) {
  start_devsim();
  const fs::path config = devsim_daemon_config();
  start_benchd(config);
  const json submitted = call(submit_request(campaign));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  wait_status([](const json& s) { return at_trial(s, 1); }, 60s);
  std::this_thread::sleep_for(1500ms);  // into the next trial's window
  EXPECT_EQ(benchd_->finish(SIGKILL).exit_code, 128 + SIGKILL);
  ASSERT_TRUE(fs::exists(address_.socket));

  start_benchd(config);
  const json entry = wait_finished(submitted["queue_id"], 120s);
  EXPECT_EQ(entry["outcome"], "complete");
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  expect_every_trial_once(results, 3);
  EXPECT_GE(find_event(results, "campaign", "resumed: 1 trials"), 0) << results["events"].dump(1);
  // A window the kill cut short is kept, marked, and named in the events.
  for (const auto& f : fs::directory_iterator(dir_ / "data" / "recordings")) {
    const std::string name = f.path().filename().string();
    if (name.find(".interrupted.log") != std::string::npos) {
      EXPECT_GE(find_event(results, "recording", name), 0) << name;
    }
  }
}

// A campaign is its whole text, as submitted: `bench submit` sends the campaign and the file it
// includes, so an include edited after a kill -9 changes nothing that runs (no series of two
// setups). The bench config is the daemon's own file: edited before a restart, the resume is
// refused naming it, and the campaign ends in error instead of staying running.
TEST_F(Benchd, ResumesTheTextsSubmittedAndRefusesAnEditedBench) {
  std::string steps = test_text::read_text(campaign);
  steps.replace(steps.find("name: daemon-warm"), 17, "name: included");
  test_text::write_text(dir_ / "inc.yaml", steps);
  test_text::write_text(dir_ / "top.yaml", "name: top\nsteps:\n  - include: inc.yaml\n");
  start_devsim();
  const fs::path config = devsim_daemon_config();
  start_benchd(config);
  const test_process::RunResult submitted = test_process::run(
      {BENCH_EXECUTABLE, "submit", "--socket", address_.socket, (dir_ / "top.yaml").string()});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  const auto kill_at = [&](int trials) {
    wait_status([&](const json& s) { return at_trial(s, trials); }, 60s);
    EXPECT_EQ(benchd_->finish(SIGKILL).exit_code, 128 + SIGKILL);
  };
  kill_at(1);
  std::string edited = steps;
  for (std::size_t at = edited.find("outer_deg: "); at != std::string::npos;
       at = edited.find("outer_deg: ", at + 1))
    edited.replace(at, 11, "outer_deg: 4");  // 0, 90, 180 become 40, 490, 4180
  test_text::write_text(dir_ / "inc.yaml", edited);
  start_benchd(config);
  kill_at(2);
  const fs::path bench_file = dir_ / "bench.yaml";
  test_text::write_text(bench_file, test_text::read_text(bench_file) + "# edited\n");
  start_benchd(config);

  const json entry = wait_finished(1, 120s);
  EXPECT_EQ(entry["outcome"], "error");
  EXPECT_THAT(entry["message"].get<std::string>(), HasSubstr(bench_file.string() + ": changed"));
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  EXPECT_EQ(results["state"], "error");
  ASSERT_EQ(results["trials"].size(), 2U) << results.dump();
  // The submitted headings, within the table's in-position band (0.001 deg, bench.devsim.yaml);
  // the edited include would have asked for 40 and 490 deg.
  EXPECT_NEAR(results["trials"][0]["truth_heading_deg"].get<double>(), 0.0, 1e-3);
  EXPECT_NEAR(results["trials"][1]["truth_heading_deg"].get<double>(), 90.0, 1e-3);
}

// Pause holds the campaign with the bench safe, resume repeats the trial, abort ends it. The
// status shows the window being recorded with its accelerometer error, and since when the
// campaign is paused; a running or finished entry cannot be cancelled.
TEST_F(Benchd, PausesResumesAndAborts) {
  start_devsim();
  start_benchd(devsim_daemon_config());
  const json submitted = call(submit_request(campaign));
  // A snapshot whose half second brought samples (over socketcand one may bring none).
  const json window = wait_status(
      [](const json& s) {
        return s["state"] == "running" && s["window"]["recording"] == true &&
               s["window"]["accel_error_mg"][0].is_number();
      },
      60s);
  // The first trial's window at heading 0 on the simulated IMU (docs/imu-model.md): what is
  // left of the warm-up transient after a 60 s preheat, at most its whole amplitude (0.29,
  // 0.22, 0.44 mg on x, y, z: the 5-minute change over 1 - exp(-300/500), +12 % of spread and
  // ambient), a turn-on bias of 20 micro-g (1-sigma), up to 60 micro-g of scale factor and
  // misalignment, under 0.1 mg of thermal bias within 2 deg C of 21 deg C, and 14 micro-g of
  // white noise over half a second: under 0.75 mg (seed 1: about -0.25, 0.24, -0.35 mg). 1 mg
  // bounds it and still catches a unit slip (m/s^2 would read 10 times this, g 1/1000).
  ASSERT_EQ(window["window"]["accel_error_mg"].size(), 3U) << window.dump();
  for (const json& a : window["window"]["accel_error_mg"]) {
    ASSERT_TRUE(a.is_number()) << window.dump();
    EXPECT_LT(std::abs(a.get<double>()), 1.0) << window.dump();
  }
  EXPECT_EQ(window["suspension"]["since_utc"], nullptr);
  EXPECT_FALSE(call({{"call", "resume"}})["ok"]) << "nothing is paused yet";
  const std::string before = procedures::store::utc_now();
  ASSERT_TRUE(call({{"call", "pause"}})["ok"]);
  const json paused = wait_status([](const json& s) { return s["state"] == "paused"; }, 60s);
  expect_stopped(paused);
  ASSERT_TRUE(paused["suspension"]["since_utc"].is_string()) << paused.dump();
  // The same ISO 8601 format as the store's times, so they compare as text.
  EXPECT_GE(paused["suspension"]["since_utc"].get<std::string>(), before);
  EXPECT_LE(paused["suspension"]["since_utc"].get<std::string>(), procedures::store::utc_now());
  EXPECT_FALSE(paused["window"]["recording"]) << "the interrupted window is not recorded";
  EXPECT_EQ(paused["window"]["accel_error_mg"][0], nullptr);
  const json running = call({{"call", "cancel"}, {"queue_id", submitted["queue_id"]}});
  EXPECT_FALSE(running["ok"]);
  EXPECT_EQ(running["error"], "entry 1 is running: abort stops it");
  ASSERT_TRUE(call({{"call", "resume"}})["ok"]);
  const json resumed = wait_status([](const json& s) { return s["state"] == "running"; }, 60s);
  EXPECT_EQ(resumed["suspension"]["since_utc"], nullptr) << resumed.dump();
  ASSERT_TRUE(call({{"call", "abort"}})["ok"]);
  const json entry = wait_finished(submitted["queue_id"], 60s);
  EXPECT_EQ(entry["outcome"], "aborted");
  const json finished = call({{"call", "cancel"}, {"queue_id", submitted["queue_id"]}});
  EXPECT_EQ(finished["error"], "entry 1 has finished already");
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  EXPECT_GE(find_event(results, "pause", "paused by the operator"), 0);
  EXPECT_GE(find_event(results, "resume", "resumed by the operator"), 0);
  EXPECT_GE(find_event(results, "campaign", "aborted by the operator"), 0);
  EXPECT_FALSE(call({{"call", "abort"}})["ok"]) << "nothing runs any more";
}

// Bad requests get an error reply naming the fault, and none changes the queue; over TCP every
// request needs the token; the socket is the lab group's (0660).
TEST_F(Benchd, RefusesBadRequestsAndChangesNothing) {
  const std::string token = "0123456789abcdef-token";
  start_benchd(daemon_config(
      source_dir + "/configs/bench.sim.yaml",
      "tcp: {address: 127.0.0.1, port: 0, token: " + token + "}\nmax_request_bytes: 65536\n"));
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  ASSERT_THAT(*tcp, testing::StartsWith("tcp "));
  struct stat st {};
  ASSERT_EQ(::stat(address_.socket.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660);

  bench::daemon::DaemonAddress over_tcp{"", tcp->substr(4), ""};
  const json no_token = bench::daemon::call_daemon(over_tcp, {{"call", "list"}});
  EXPECT_FALSE(no_token["ok"]);
  EXPECT_THAT(no_token["error"].get<std::string>(), HasSubstr("token"));
  over_tcp.token = "wrong-token-wrong-token";
  EXPECT_FALSE(bench::daemon::call_daemon(over_tcp, submit_request(campaign))["ok"]);
  over_tcp.token = token;
  EXPECT_TRUE(bench::daemon::call_daemon(over_tcp, {{"call", "list"}})["ok"]);

  const auto raw = [&](const std::string& line) { return json::parse(raw_call(line)); };
  EXPECT_THAT(raw("{\"call\": \"submit\", ")["error"].get<std::string>(), HasSubstr("not JSON"));
  EXPECT_THAT(raw("[1, 2]")["error"].get<std::string>(), HasSubstr("JSON object"));
  EXPECT_THAT(raw(std::string(100000, 'x'))["error"].get<std::string>(), HasSubstr("longer than"));
  const auto error = [&](const json& request) {
    const json r = call(request);
    EXPECT_FALSE(r["ok"]) << request.dump();
    return r.value("error", std::string());
  };
  EXPECT_THAT(error({{"call", "launch"}}), HasSubstr("unknown call 'launch'"));
  EXPECT_THAT(error({{"verb", "list"}}), HasSubstr("no \"call\""));
  EXPECT_THAT(error({{"call", "list"}, {"all", true}}), HasSubstr("takes no key 'all'"));
  EXPECT_THAT(error({{"call", "submit"}, {"file", "campaign.yaml"}}), HasSubstr("absolute"));
  EXPECT_THAT(error({{"call", "submit"}, {"file", campaign}}), HasSubstr("needs \"files\""));
  EXPECT_THAT(
      error(
          {{"call", "submit"}, {"file", (dir_ / "none.yaml").string()}, {"files", json::object()}}),
      HasSubstr("none.yaml: was not sent"));
  test_text::write_text(dir_ / "bad.yaml", "name: bad\nsteps:\n  - kind: dance\n");
  EXPECT_THAT(error(submit_request((dir_ / "bad.yaml").string())), HasSubstr("bad.yaml"));
  EXPECT_THAT(error({{"call", "results"}, {"campaign_id", "one"}}), HasSubstr("integer"));
  EXPECT_THAT(error({{"call", "results"}, {"campaign_id", 99}}), HasSubstr("no campaign 99"));
  EXPECT_THAT(error({{"call", "pause"}}), HasSubstr("no campaign is running"));
  EXPECT_THAT(error({{"call", "cancel"}}), HasSubstr("needs \"queue_id\": an integer"));
  EXPECT_THAT(error({{"call", "cancel"}, {"queue_id", "1"}}), HasSubstr("an integer"));
  EXPECT_THAT(error({{"call", "cancel"}, {"queue_id", 1.5}}), HasSubstr("an integer"));
  EXPECT_EQ(error({{"call", "cancel"}, {"queue_id", 99}}), "no queue entry 99");
  json dry = submit_request(campaign);
  dry["dry_run"] = "yes";
  EXPECT_THAT(error(dry), HasSubstr("\"dry_run\" is true or false"));
  EXPECT_TRUE(call({{"call", "list"}})["queue"].empty());
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// A dry-run submission answers the plan `bench run --dry-run --json` prints for the same file,
// and queues nothing.
TEST_F(Benchd, DryRunSubmissionGivesThePlanOfBenchRunAndQueuesNothing) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  const json before = call({{"call", "list"}});
  json request = submit_request(campaign);
  request["dry_run"] = true;
  const json planned = call(request);
  ASSERT_TRUE(planned["ok"]) << planned.dump();
  EXPECT_EQ(planned["campaign"], "daemon-warm");
  const test_process::RunResult dry = test_process::run(
      {BENCH_EXECUTABLE, "run", campaign, "--bench", source_dir + "/configs/bench.sim.yaml",
       "--out", (dir_ / "none").string(), "--dry-run", "--json"});
  ASSERT_EQ(dry.exit_code, 0) << dry.err;
  json printed = json::parse(dry.out);
  EXPECT_EQ(planned["plan"]["units"], 3);
  EXPECT_EQ(planned["plan"]["units"], printed["units"]);
  EXPECT_EQ(planned["plan"]["estimated_s"], printed["estimated_s"]);
  // The same plan, step by step: printed less the campaign's name and the bench file.
  printed.erase("campaign");
  printed.erase("bench");
  EXPECT_EQ(planned["plan"], printed);
  EXPECT_EQ(call({{"call", "list"}}), before);
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// The daemon opens no file for its caller: `bench submit` reads the files with the caller's own
// rights and sends their texts, so a path alone (a secret only root can read, a FIFO) is refused
// at once without a byte of it, and the API goes on answering. What the client cannot use is
// refused by the client: a FIFO or a device at once, naming it; and a file that is no campaign
// without a line of it in the message.
TEST_F(Benchd, SubmitReadsNoFileForItsCaller) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  const fs::path secret = dir_ / "secret.yaml";
  test_text::write_text(secret, "root:$6$salt$secrethash:20228:0:99999:7:::\n");
  ASSERT_EQ(::chmod(secret.c_str(), 0600), 0);
  const fs::path fifo = dir_ / "fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);

  for (const fs::path& file : {secret, fifo, fs::path("/dev/zero")}) {
    const json r = call({{"call", "submit"}, {"file", file.string()}, {"files", json::object()}});
    EXPECT_FALSE(r["ok"]) << r.dump();
    EXPECT_EQ(r["error"], file.string() + ": was not sent with the campaign") << r.dump();
  }
  const auto submit = [&](const fs::path& file) {
    const auto start = std::chrono::steady_clock::now();
    const test_process::RunResult r =
        test_process::run({BENCH_EXECUTABLE, "submit", "--socket", address_.socket, file.string()});
    EXPECT_NE(r.exit_code, 0) << r.out;
    EXPECT_LT(std::chrono::steady_clock::now() - start, 10s) << file;
    EXPECT_THAT(r.err, HasSubstr(file.string() + ":"));
    return r.err;
  };
  const std::string secret_error = submit(secret);
  EXPECT_THAT(secret_error, testing::Not(HasSubstr("secrethash")));
  EXPECT_THAT(secret_error, testing::Not(HasSubstr("root:")));
  EXPECT_THAT(submit(fifo), HasSubstr("is a FIFO (named pipe), not a file"));
  EXPECT_THAT(submit("/dev/zero"), HasSubstr("is a character device, not a file"));
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
  EXPECT_TRUE(call({{"call", "list"}})["queue"].empty());
}

// A device profile path that names a file which is no profile (here a password file): benchd
// does not start, and its message names the file without a line of it.
TEST_F(Benchd, RefusesAProfileThatIsNoProfileWithoutItsContent) {
  const fs::path secret = dir_ / "shadow";
  test_text::write_text(secret, "root:$6$salt$secrethash:20228:0:99999:7:::\n");
  ASSERT_EQ(::chmod(secret.c_str(), 0600), 0);
  std::string bench = test_text::read_text(source_dir + "/configs/bench.sim.yaml");
  const auto at = bench.find("profile: turntable-3axis");
  ASSERT_NE(at, std::string::npos);
  bench.replace(at, 24, "profile: " + secret.string());
  test_text::write_text(dir_ / "bench.yaml", bench);
  const test_process::RunResult r = test_process::run(
      {BENCHD_EXECUTABLE, "--config", daemon_config((dir_ / "bench.yaml").string()).string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr(secret.string() + ":1:"));
  EXPECT_THAT(r.err, testing::Not(HasSubstr("secrethash")));
  EXPECT_THAT(r.err, testing::Not(HasSubstr("root:")));
}

// A TCP listener without a real token, loopback included: benchd does not start, and says why
// (a local user could otherwise bypass the Unix socket's 0660).
TEST_F(Benchd, RefusesATcpListenerWithoutARealToken) {
  const auto start = [this](const std::string& tcp) {
    return test_process::run(
        {BENCHD_EXECUTABLE, "--config",
         daemon_config(source_dir + "/configs/bench.sim.yaml", "tcp: " + tcp + "\n").string()});
  };
  for (const std::string address : {"0.0.0.0", "127.0.0.1"}) {
    const test_process::RunResult r = start("{address: " + address + ", port: 0}");
    EXPECT_EQ(r.exit_code, 2) << address;
    EXPECT_THAT(r.err, HasSubstr("needs a token")) << address;
  }
  for (const std::string token :
       {"'                '", "'short-token'", "'0123456789 abcdef'", "\"0123456789abcdef\\t\""}) {
    const test_process::RunResult r = start("{address: 127.0.0.1, port: 0, token: " + token + "}");
    EXPECT_EQ(r.exit_code, 2) << token;
    EXPECT_THAT(r.err, HasSubstr("tcp.token: a token needs 16 characters at least")) << token;
  }
  EXPECT_FALSE(fs::exists(dir_ / "data" / "benchd.sock"));
}

// More connections than max_connections, over both listeners together: the extra one is told
// why in one line and closed, the others are served, and a freed place is taken again.
TEST_F(Benchd, RefusesAConnectionOverTheCap) {
  const std::string token = "0123456789abcdef-token";
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml",
                             "max_connections: 4\nreserved_connections: 0\n"
                             "tcp: {address: 127.0.0.1, port: 0, token: " +
                                 token + "}\n"));
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  const std::string port = tcp->substr(tcp->rfind(':') + 1);
  std::vector<RawClient> held;
  held.emplace_back(address_.socket);
  held.emplace_back(address_.socket);
  held.emplace_back("", port);
  held.emplace_back("", port);
  const json status = {{"call", "status"}, {"token", token}};
  for (RawClient& c : held) {
    ASSERT_TRUE(c.connected());
    EXPECT_TRUE(c.request(status, 5s)["ok"]);  // admitted and served
  }
  for (const std::string via : {"unix", "tcp"}) {
    RawClient extra = via == "unix" ? RawClient(address_.socket) : RawClient("", port);
    const std::optional<std::string> refusal = extra.line(5s);
    ASSERT_TRUE(refusal);
    const json r = json::parse(*refusal);
    EXPECT_FALSE(r["ok"]);
    EXPECT_THAT(r["error"].get<std::string>(), HasSubstr("at most 4 connections"));
    EXPECT_FALSE(extra.line(5s));
    EXPECT_TRUE(extra.closed());
  }
  held.pop_back();
  // The daemon sees the close on its next read; until then the place is still taken.
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  json reply;
  while (std::chrono::steady_clock::now() < deadline) {
    RawClient again(address_.socket);
    reply = again.request(status, 5s);
    if (!reply.is_null() && reply["ok"] == true) break;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(reply["ok"]) << reply.dump();
}

// One peer cannot take every place: a TCP peer (an address) gets max_connections_per_peer, the
// next address the rest of TCP's share, and the last reserved_connections places are the Unix
// socket's, where `bench status` is answered all the while. A client learns why it is refused.
TEST_F(Benchd, KeepsPlacesForOtherPeersAndForTheUnixSocket) {
  const std::string token = "0123456789abcdef-token";
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml",
                             "max_connections: 8\nreserved_connections: 2\n"
                             "max_connections_per_peer: 4\n"
                             "tcp: {address: 127.0.0.1, port: 0, token: " +
                                 token + "}\n"));
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  const std::string port = tcp->substr(tcp->rfind(':') + 1);
  // Each client asks without the token: an admitted one is told that, a refused one why.
  const auto flood = [&](std::vector<RawClient>& held, const std::string& from, int count) {
    std::vector<std::string> refusals;
    for (int i = 0; i < count; ++i) {
      RawClient c("", port, from);
      EXPECT_TRUE(c.connected()) << from;
      const json r = c.request({{"call", "status"}}, 5s);
      const std::string error = r.value("error", "");
      if (error.find("needs the daemon's token") != std::string::npos) {
        held.push_back(std::move(c));
      } else {
        refusals.push_back(error);
      }
    }
    return refusals;
  };
  std::vector<RawClient> held;
  const std::vector<std::string> one = flood(held, "127.0.0.1", 10);
  EXPECT_EQ(held.size(), 4U);
  ASSERT_EQ(one.size(), 6U);
  EXPECT_THAT(one[0], HasSubstr("at most 4 connections at once to one peer "
                                "(max_connections_per_peer), and 127.0.0.1 holds them"));
  const std::vector<std::string> other = flood(held, "127.0.0.2", 3);
  EXPECT_EQ(held.size(), 6U);
  ASSERT_EQ(other.size(), 1U);
  EXPECT_THAT(other[0], HasSubstr("the last 2 of them over its Unix socket only "
                                  "(reserved_connections)"));
  const test_process::RunResult status =
      test_process::run({BENCH_EXECUTABLE, "status", "--socket", address_.socket});
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_EQ(status.out, "benchd: idle\n");
  held.emplace_back(address_.socket);
  held.emplace_back(address_.socket);
  for (std::size_t i = held.size() - 2; i < held.size(); ++i)
    EXPECT_TRUE(held[i].request({{"call", "status"}}, 5s)["ok"]);
  RawClient over(address_.socket);
  const std::optional<std::string> refusal = over.line(5s);
  ASSERT_TRUE(refusal);
  EXPECT_THAT(json::parse(*refusal)["error"].get<std::string>(),
              HasSubstr("at most 8 connections at once"));
}

// A refused request is logged with its size and why, never its bytes, and at most ten such lines
// a minute, however many a client without the token sends; a submitted path is logged escaped,
// so that a line end in it forges no line of the log.
TEST_F(Benchd, LogsARefusedRequestBySizeNotBytesAndEscapesSubmittedPaths) {
  const std::string token = "0123456789abcdef-token";
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml",
                             "max_request_bytes: 65536\n"
                             "tcp: {address: 127.0.0.1, port: 0, token: " +
                                 token + "}\n"));
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  const std::string port = tcp->substr(tcp->rfind(':') + 1);
  const std::string forged_line = "2026-12-25T00:00:00.000 info [c- s- t-] forged";
  const std::string forged = campaign + "\n" + forged_line;
  json request = submit_request(campaign);
  request["files"][forged] = request["files"][campaign];
  request["file"] = forged;
  const json queued = call(request);
  EXPECT_TRUE(queued["ok"]) << queued.dump();
  // A refusal that quotes the request in its reply (the call's name) quotes none of it in the log.
  RawClient unknown(address_.socket);
  EXPECT_THAT(unknown.request({{"call", std::string(60000, 'B')}}, 5s)["error"].get<std::string>(),
              HasSubstr("unknown call 'BBBB"));
  for (int i = 0; i < 30; ++i) {
    RawClient c("", port);
    c.send(std::string(60000, 'B') + "\n");
    EXPECT_THAT(c.line(5s).value_or(""), HasSubstr("not JSON"));
  }
  EXPECT_EQ(call({{"call", "status"}})["ok"], true);
  const std::string log = test_text::read_text(dir_ / "data" / "benchd.log");
  EXPECT_THAT(log, testing::Not(HasSubstr(std::string(64, 'B'))));
  EXPECT_THAT(log, HasSubstr("API request refused (60000 bytes over TCP): not JSON"));
  EXPECT_THAT(log,
              HasSubstr("API request refused (60011 bytes over the Unix socket): unknown call"));
  std::size_t refusals = 0;
  for (std::string_view rest = log; const auto line = devices::take_line(rest);) {
    EXPECT_FALSE(line->starts_with(forged_line)) << "a forged line: " << *line;
    refusals += line->find("API request refused (") != std::string_view::npos ? 1 : 0;
  }
  EXPECT_LE(refusals, 10U);
  EXPECT_THAT(log, HasSubstr("\\n" + forged_line));
  EXPECT_LT(log.size(), 20000U) << "the refused requests' bytes reached the log";
}

// The default cap leaves room for what benchd has always served: 200 clients at once.
TEST_F(Benchd, ServesTwoHundredClientsAtOnceByDefault) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  std::vector<RawClient> clients;
  for (int i = 0; i < 200; ++i) {
    clients.emplace_back(address_.socket);
    ASSERT_TRUE(clients.back().connected()) << i;
  }
  for (int round = 0; round < 3; ++round) {
    for (RawClient& c : clients)
      c.send(json{{"call", "status"}}.dump() + "\n");
    std::size_t served = 0;
    for (RawClient& c : clients) {
      const std::optional<std::string> reply = c.line(10s);
      served += reply && json::parse(*reply)["ok"] == true ? 1 : 0;
    }
    EXPECT_EQ(served, clients.size()) << "round " << round;
  }
}

// A client that starts a line and never ends it is refused and closed after line_timeout_s
// (over TCP and the Unix socket), one that sends nothing after idle_timeout_s; status answers
// all the while.
TEST_F(Benchd, ClosesConnectionsThatHoldHalfALineOrNothing) {
  const std::string token = "0123456789abcdef-token";
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml",
                             "line_timeout_s: 1\nidle_timeout_s: 3\n"
                             "tcp: {address: 127.0.0.1, port: 0, token: " +
                                 token + "}\n"));
  const std::optional<std::string> tcp = benchd_->read_line(10s);
  ASSERT_TRUE(tcp);
  const auto began = std::chrono::steady_clock::now();
  RawClient half_tcp("", tcp->substr(tcp->rfind(':') + 1));
  RawClient half_unix(address_.socket);
  RawClient idle(address_.socket);
  half_tcp.send("{\"call\": \"sta");
  half_unix.send("{\"call\": \"sta");
  for (int i = 0; i < 5; ++i) {
    const auto asked = std::chrono::steady_clock::now();
    EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
    // Served at once, not behind the half lines (a reply takes milliseconds; 0.5 s is slack for
    // a loaded machine, and still half the line timeout).
    EXPECT_LT(std::chrono::steady_clock::now() - asked, 500ms);
    std::this_thread::sleep_for(100ms);
  }
  for (RawClient* half : {&half_tcp, &half_unix}) {
    const std::optional<std::string> refusal = half->line(5s);
    ASSERT_TRUE(refusal);
    EXPECT_THAT(json::parse(*refusal)["error"].get<std::string>(),
                HasSubstr("did not end within 1 s (line_timeout_s)"));
    EXPECT_FALSE(half->line(2s));
    EXPECT_TRUE(half->closed());
  }
  // The line timeout counts from the line's first byte: 1 s, give or take the loop's latency.
  EXPECT_GE(std::chrono::steady_clock::now() - began, 900ms);
  EXPECT_FALSE(idle.line(5s));
  EXPECT_TRUE(idle.closed());
  const auto idle_for = std::chrono::steady_clock::now() - began;
  EXPECT_GE(idle_for, 2900ms);
  EXPECT_LT(idle_for, 5s);
}

// A full circle in steps too fine to run (1e-9 deg would be 3.6e11 trials) is refused before it
// is expanded, by `bench run --dry-run` and by a submission alike, naming the key; the daemon
// answers at once and stays up.
TEST_F(Benchd, RefusesAFullCircleStepTooFineToRun) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  for (const std::string step : {"1e-9", "0.0001"}) {
    const fs::path file = dir_ / "fine.yaml";
    test_text::write_text(file,
                          "name: fine\nsteps:\n  - kind: series\n    name: s\n"
                          "    start: warm\n    full_circle: {step_deg: " +
                              step + "}\n");
    const std::string where = file.string() + ":6:steps[0].full_circle.step_deg";
    const auto asked = std::chrono::steady_clock::now();
    const test_process::RunResult dry =
        test_process::run({BENCH_EXECUTABLE, "run", file.string(), "--bench",
                           source_dir + "/configs/bench.sim.yaml", "--dry-run"});
    EXPECT_NE(dry.exit_code, 0) << step;
    EXPECT_THAT(dry.err, HasSubstr(where)) << step;
    EXPECT_THAT(dry.err, HasSubstr("is outside [1, 180] deg")) << step;
    const json submitted = call(submit_request(file.string()));
    EXPECT_FALSE(submitted["ok"]) << step;
    EXPECT_THAT(submitted["error"].get<std::string>(), HasSubstr(where)) << step;
    // Refused by reading, not by expanding: seconds would mean the plan was built.
    EXPECT_LT(std::chrono::steady_clock::now() - asked, 5s) << step;
  }
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// The connection cap must leave the bench its own descriptors: a cap that does not fit in the
// open-file limit is refused at start, naming the limit.
TEST_F(Benchd, RefusesACapThatLeavesTheBenchNoDescriptors) {
  const test_process::RunResult r = test_process::run(
      {"/usr/bin/prlimit", "--nofile=150:150", BENCHD_EXECUTABLE, "--config",
       daemon_config(source_dir + "/configs/bench.sim.yaml", "max_connections: 64\n").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("max_connections: 64 connections and the 128 descriptors"));
  EXPECT_THAT(r.err, HasSubstr("exceed the open-file limit 150"));
}

}  // namespace
