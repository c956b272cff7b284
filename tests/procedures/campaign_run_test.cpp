// Campaigns run end to end against the simulators, through the same drivers, Modbus servers and
// CAN link as `bench run`: every step kind, resume after SIGKILL or SIGINT, the dry run, and
// refusals before anything moves. (Independence of the time scale: determinism_test.cpp.)
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sys/mount.h>

#include "alignment/units.hpp"
#include "bench/version.hpp"
#include "devices/can/candump_log.hpp"
#include "devices/recording/sample_csv.hpp"
#include "devices/sim/simulated_bench.hpp"
#include "procedures/bench.hpp"
#include "procedures/store/coefficient_files.hpp"
#include "procedures/store/runner_lock.hpp"
#include "procedures/trial.hpp"
#include "reports/exports.hpp"
#include "reports/report.hpp"
#include "tests/procedures/campaign_fixture.hpp"
#include "tests/process.hpp"
#include "tests/store_files.hpp"

namespace {

using namespace campaign_test;
using procedures::CampaignState;
using procedures::CoefficientKind;
using procedures::CompensationSet;
using procedures::Outcome;
using procedures::TrialRecord;
using namespace std::chrono_literals;

const std::string bench_config = source("configs/bench.sim.yaml").string();

std::map<std::string, std::vector<TrialRecord>> trials_by_step(const procedures::Store& store,
                                                               std::int64_t id) {
  std::map<std::string, std::vector<TrialRecord>> by;
  for (TrialRecord& t : store.trials(id))
    by[t.step_name].push_back(std::move(t));
  return by;
}

const procedures::AlignmentRecord& with_set(const TrialRecord& t, CompensationSet set) {
  for (const procedures::AlignmentRecord& a : t.alignments) {
    if (a.compensation == set) return a;
  }
  throw std::runtime_error("no alignment with that set");
}

// The IMU at 50 Hz: every step kind, a quarter of the frames (the paper's 200 Hz runs in the
// other tests and in paper-all).
constexpr double every_step_rate_hz = 50.0;

TEST(CampaignRun, EveryStepKindRunsAgainstTheSimulators) {
  TempDir dir;
  const std::int64_t id = run_in_process(source("tests/procedures/campaigns/every-step.yaml"),
                                         dir.path(), 0.0, every_step_rate_hz);
  procedures::Store store(dir.path() / "bench.sqlite");
  ASSERT_EQ(store.campaign(id)->state, CampaignState::complete);
  for (const procedures::StepRecord& s : store.steps(id))
    EXPECT_TRUE(s.done) << s.name;

  auto trials = trials_by_step(store, id);
  // soak + align: the IMU powered in a 25 C chamber, aligned at a tilted attitude. Truth is the
  // table's encoder attitude; the 2-minute window leaves tilt errors of a few arcseconds (a
  // 20 micro-g bias tilts 4 arcsec) and heading within the warm-up's 0.3 deg.
  ASSERT_EQ(trials["align-45"].size(), 1U);
  const TrialRecord& aligned = trials["align-45"][0];
  EXPECT_NEAR(aligned.truth_heading_deg, 45.0, 1e-3);
  EXPECT_NEAR(aligned.truth_pitch_deg, 5.0, 1e-3);
  EXPECT_NEAR(aligned.truth_roll_deg, -10.0, 1e-3);
  EXPECT_NEAR(aligned.chamber_temp_c, 25.0, 0.2);  // the bench's stable band
  const procedures::AlignmentRecord& a = with_set(aligned, CompensationSet::none);
  EXPECT_EQ(a.outcome, Outcome::pass) << a.message;
  EXPECT_LT(std::abs(a.heading_error_deg), 0.5);
  EXPECT_LT(std::abs(a.pitch_error_deg), 0.01);
  EXPECT_LT(std::abs(a.roll_error_deg), 0.01);

  // Both calibrations stored their coefficients for the IMU, from this campaign.
  const auto temperature = store.latest_coefficients("SIM-0001", CoefficientKind::temperature);
  const auto slope = store.latest_coefficients("SIM-0001", CoefficientKind::slope);
  ASSERT_TRUE(temperature && slope);
  EXPECT_EQ(temperature->campaign_id, id);
  EXPECT_EQ(slope->campaign_id, id);
  // The sensor lags the air (case time constant 30 min): the profile 20 -> 30 -> 10 C with its
  // ramps, stable waits and 10 min dwells takes it over some degrees around 23 C, all of which
  // the fit covers where it dwelt long enough for full bins (200 samples per 0.01 C); the slope
  // cubic covers the rise from power-on (self-heating approaches 1 C with a 10 min time
  // constant: 0.63 C in 10 min); the slope cubic covers the warm-up left from a cold start's
  // (all of it) down to none, and the set has the unit's time constants.
  EXPECT_GT(temperature->axes[0].cubic.x_max - temperature->axes[0].cubic.x_min, 3.0);
  EXPECT_EQ(slope->axes[0].cubic.x_min, 0.0);
  EXPECT_GT(slope->axes[0].cubic.x_max, 0.95);
  EXPECT_TRUE(procedures::has_warmup_argument(*slope));

  // Series: each trial at its position, aligned once per compensation set from one recording.
  ASSERT_EQ(trials["cold"].size(), 2U);
  ASSERT_EQ(trials["warm"].size(), 2U);
  double raw_cold = 0.0;
  double compensated_cold = 0.0;
  for (const TrialRecord& t : trials["cold"]) {
    EXPECT_EQ(t.alignments.size(), 3U);
    for (const procedures::AlignmentRecord& r : t.alignments)
      EXPECT_EQ(r.outcome, Outcome::pass) << r.message;
    raw_cold += std::abs(with_set(t, CompensationSet::none).heading_error_deg);
    compensated_cold += std::abs(with_set(t, CompensationSet::temperature_slope).heading_error_deg);
  }
  EXPECT_NEAR(trials["cold"][0].truth_heading_deg, 30.0, 1e-3);
  EXPECT_NEAR(trials["cold"][1].truth_heading_deg, 210.0, 1e-3);
  // A cold start's warm-up ramp costs about 0.3 deg at these headings; eq. 15 + 16 take most of
  // it away (what is left is noise and drift, ~0.05 deg per trial).
  EXPECT_GT(raw_cold / 2.0, 0.2);
  EXPECT_LT(compensated_cold, 0.5 * raw_cold);
  for (const TrialRecord& t : trials["warm"]) {
    EXPECT_NEAR(t.truth_heading_deg, 300.0, 1e-3);
    EXPECT_NEAR(t.truth_pitch_deg, -3.0, 1e-3);
    for (const procedures::AlignmentRecord& r : t.alignments)
      EXPECT_EQ(r.outcome, Outcome::pass) << r.message;
  }
  // A restart: preheated 10 minutes, off for 10 s, aligned from power-on. The bench switched it
  // each time, so its history tells what is left of its warm-up (a quarter or so: 10 minutes of
  // preheat leave some of it, and 10 s off hardly add), which eq. 16 corrects.
  ASSERT_EQ(trials["restart"].size(), 1U);
  const TrialRecord& restart = trials["restart"][0];
  EXPECT_EQ(restart.start, procedures::Start::restart);
  ASSERT_FALSE(restart.power_history.intervals_s.empty());
  EXPECT_NEAR(restart.power_history.intervals_s.back(), -10.0, 1.0);
  const procedures::AlignmentRecord& both = with_set(restart, CompensationSet::temperature_slope);
  EXPECT_EQ(both.outcome, Outcome::pass) << both.message;
  EXPECT_EQ(both.slope_use, alignment::SlopeUse::applied);
  EXPECT_EQ(both.note, "");

  // Every trial's raw recording is kept: one CAN FD frame per sample, from the window's start
  // to the end of the bench's last wait (at most a monitor interval and a simulation slice, 100
  // samples at 50 Hz, after the window).
  for (const auto& [step, list] : trials) {
    for (const TrialRecord& t : list) {
      const fs::path log = dir.path() / "recordings" / t.recording;
      ASSERT_TRUE(fs::exists(log)) << log;
      const std::size_t frames = devices::can::read_candump(log).size();
      EXPECT_GE(frames, t.samples) << log;
      EXPECT_LE(frames, t.samples + 100) << log;
      EXPECT_EQ(t.samples, procedures::window_samples(120.0, every_step_rate_hz));
      EXPECT_EQ(t.lost_samples, 0U);
    }
  }
  // The events tell the story: every step started and finished, both fits stored.
  std::size_t started = 0;
  std::size_t calibrations = 0;
  for (const procedures::EventRecord& e : store.events(id)) {
    if (e.kind == "step" && e.message.starts_with("started")) ++started;
    if (e.kind == "calibration" && e.message.find("coefficients stored") != std::string::npos) {
      ++calibrations;
    }
  }
  EXPECT_EQ(started, store.steps(id).size());
  EXPECT_EQ(started, 10U);
  EXPECT_EQ(calibrations, 4U);

  // The characterisation steps: six positions and six rate runs committed, each a point, and
  // both triads fitted from them (their accuracy: characterisation_test.cpp). The triads came
  // after the eq. 15 set: they are not applied under it (procedures::to_compensation).
  const auto accel_triad =
      store.latest_coefficients("SIM-0001", CoefficientKind::accelerometer_triad);
  const auto gyro_triad = store.latest_coefficients("SIM-0001", CoefficientKind::gyro_triad);
  ASSERT_TRUE(accel_triad && gyro_triad);
  EXPECT_EQ(accel_triad->source, "step tumble");
  EXPECT_EQ(gyro_triad->source, "step rate-runs");
  const alignment::ImuCompensation latest = procedures::latest_compensation(store, "SIM-0001");
  EXPECT_FALSE(latest.accel_triad);
  EXPECT_TRUE(latest.gyro_triad);
  const auto steps = store.steps(id);
  for (std::size_t i = 7; i < steps.size(); ++i) {
    EXPECT_EQ(steps[i].done_trials, steps[i].total_trials) << steps[i].name;
    EXPECT_EQ(store.calibration_points(id, i).size(), steps[i].total_trials) << steps[i].name;
  }
  EXPECT_EQ(steps[7].total_trials, 6U);
  EXPECT_EQ(steps[8].total_trials, 6U);
  EXPECT_EQ(steps[9].total_trials, 1U);
  EXPECT_EQ(store.calibration_points(id, 9).at(0).samples,
            procedures::window_samples(600.0, every_step_rate_hz));

  // `bench coefficients` moves them to another store, exactly.
  const std::string json = (dir.path() / "exported.json").string();
  const std::string copy = (dir.path() / "copy.sqlite").string();
  const test_process::RunResult exported_json = test_process::run(
      {BENCH_EXECUTABLE, "coefficients", "export", "--store",
       (dir.path() / "bench.sqlite").string(), "--serial", "SIM-0001", "--out", json});
  ASSERT_EQ(exported_json.exit_code, 0) << exported_json.err;
  const test_process::RunResult imported_json =
      test_process::run({BENCH_EXECUTABLE, "coefficients", "import", json, "--store", copy});
  ASSERT_EQ(imported_json.exit_code, 0) << imported_json.err;
  {
    procedures::Store other(copy);
    const auto copied = other.latest_coefficients("SIM-0001", CoefficientKind::slope);
    ASSERT_TRUE(copied);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      EXPECT_EQ(copied->axes[axis].cubic.k, slope->axes[axis].cubic.k);
      EXPECT_EQ(copied->axes[axis].cubic.rms_residual, slope->axes[axis].cubic.rms_residual);
    }
    const auto triad = other.latest_coefficients("SIM-0001", CoefficientKind::gyro_triad);
    ASSERT_TRUE(triad);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      for (std::size_t j = 0; j < 3; ++j)
        EXPECT_EQ(triad->axes[axis].triad.k[j], gyro_triad->axes[axis].triad.k[j]);
      EXPECT_EQ(triad->axes[axis].triad.bias_sigma, gyro_triad->axes[axis].triad.bias_sigma);
    }
    // Imported in the order they were stored: the triads after the eq. 15 set, as they were
    // fitted, so the copy does not apply the accelerometer triad under it either.
    EXPECT_GT(triad->id, other.latest_coefficients("SIM-0001", CoefficientKind::temperature)->id);
    EXPECT_FALSE(procedures::latest_compensation(other, "SIM-0001").accel_triad);
  }

  // The coefficients, exported, serve another campaign in another store instead of calibrating.
  const fs::path exported = dir.path() / "coefficients.yaml";
  procedures::export_coefficients({*temperature, *slope}, exported);
  const fs::path campaign = dir.path() / "imported.yaml";
  // A bench that has only seen the IMU off for minutes does not know its warm-up left: the
  // campaign powers it for an hour first, as a lab warms an IMU up.
  std::ofstream(campaign) << "name: imported\ncoefficients: coefficients.yaml\n"
                             "steps:\n"
                             "  - kind: soak\n    name: warm-up\n    imu_power: true\n"
                             "    duration_s: 3600\n"
                             "  - kind: series\n    name: warm\n    start: warm\n"
                             "    position: {outer_deg: 0}\n    preheat_s: 600\n    align: "
                             "{duration_s: 120, coarse_s: 30}\n"
                             "    compensation: [temperature+slope]\n";
  const fs::path other = dir.path() / "other";
  const std::int64_t imported = run_in_process(campaign, other, 0.0, every_step_rate_hz);
  procedures::Store other_store(other / "bench.sqlite");
  ASSERT_EQ(other_store.steps(imported).size(), 2U);  // no calibration put first
  const std::vector<TrialRecord> warm = other_store.trials(imported);
  ASSERT_EQ(warm.size(), 1U);
  EXPECT_EQ(warm[0].alignments.at(0).outcome, Outcome::pass) << warm[0].alignments[0].message;
}

// What the report reads besides the trials: the monitor log the bench wrote minute by minute,
// the cold starts' traces from their recordings, and every trial's samples exported as CSV.
TEST(CampaignRun, ReportReadsTheMonitorLogAndTheRecordings) {
  TempDir dir;
  const std::int64_t id = run_in_process(source("tests/procedures/campaigns/series.yaml"),
                                         dir.path(), 0.0, every_step_rate_hz);
  procedures::Store store(dir.path() / "bench.sqlite");
  const std::vector<TrialRecord> trials = store.trials(id);
  ASSERT_EQ(trials.size(), 4U);

  // A record per bench minute, in order. A minute holds at most a minute of samples (the bench
  // drains the IMU every 0.5 s, so a minute's edge may move a batch of 25 samples across it);
  // a minute in which the IMU was powered throughout holds a whole minute.
  const std::vector<procedures::MonitorRecord> log = store.monitor(id);
  ASSERT_GT(log.size(), 150U) << "the series take about 3 h of bench time";
  const double minute = 60.0 * every_step_rate_hz;
  std::size_t whole = 0;
  for (std::size_t i = 1; i < log.size(); ++i) {
    EXPECT_NEAR(log[i].bench_time_s - log[i - 1].bench_time_s, 60.0, 0.5 + 1e-9);
    EXPECT_LE(static_cast<double>(log[i].samples), minute + 0.5 * every_step_rate_hz);
    if (std::abs(static_cast<double>(log[i].samples) - minute) <= 0.5 * every_step_rate_hz) {
      ++whole;
      // The level IMU at rest: its error is its bias, a few mg at most for this model.
      EXPECT_LT(std::abs(log[i].accel_error_mps2[0]), 10e-3 * alignment::g0);
    }
    EXPECT_EQ(std::isnan(log[i].imu_temp_c), log[i].samples == 0);
    EXPECT_LE(log[i - 1].step_index, log[i].step_index);
  }
  // Two 5-minute preheats and four 2-minute windows at least.
  EXPECT_GE(whole, 10U);
  // The sensor temperature the log saw during each window lies within the trial's own ends.
  for (const TrialRecord& t : trials) {
    const double lo = std::min(t.start_temp_c, t.end_temp_c) - 0.05;
    const double hi = std::max(t.start_temp_c, t.end_temp_c) + 0.05;
    for (const procedures::MonitorRecord& r : log) {
      if (r.bench_time_s > t.bench_start_s + 61.0 && r.bench_time_s < t.bench_start_s + 119.0) {
        EXPECT_GE(r.imu_temp_c, lo) << t.step_name << " " << t.trial_index;
        EXPECT_LE(r.imu_temp_c, hi) << t.step_name << " " << t.trial_index;
      }
    }
  }

  devices::config::BenchConfig bench = sim_bench();
  bench.imu.rate_hz = every_step_rate_hz;
  reports::ReportSources sources;
  sources.dir = dir.path();
  const procedures::BenchSetup setup = bench::bench_setup(bench);
  sources.imu = &setup.imu;
  const reports::CampaignReport report = reports::build_report(store, id, sources);
  EXPECT_EQ(report.monitor.size(), log.size());
  // The two cold starts, a point a second through their 120 s windows, from zero.
  ASSERT_EQ(report.cold_starts.size(), 2U);
  for (const reports::ColdStartTrace& trace : report.cold_starts) {
    EXPECT_EQ(trace.series, "cold");
    EXPECT_EQ(trace.time_s.size(), 120U);
    for (std::size_t axis = 0; axis < 3; ++axis) {
      ASSERT_EQ(trace.raw_mps2[axis].size(), 120U);
      EXPECT_EQ(trace.raw_mps2[axis][0], 0.0);
    }
  }

  const auto files = reports::write_trial_samples(store, id, sources, dir.path() / "export");
  ASSERT_EQ(files.size(), trials.size());
  // A recording holds its window and what came in the bench's last drain of it (0.5 s).
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto samples = devices::recording::read_samples_csv(files[i]);
    EXPECT_GE(samples.size(), trials[i].samples) << files[i];
    EXPECT_LE(static_cast<double>(samples.size()),
              static_cast<double>(trials[i].samples) + 0.5 * every_step_rate_hz)
        << files[i];
  }
  EXPECT_EQ(files[0].filename(), "cold-001.csv");
}

// `bench run CAMPAIGN --out OUT` killed by SIGKILL once `trials` trials are committed, in the
// middle of the campaign.
void run_and_kill(const std::string& campaign, const std::string& out, std::size_t trials) {
  const fs::path store_file = fs::path(out) / "bench.sqlite";
  test_process::Child first(
      {BENCH_EXECUTABLE, "run", campaign, "--bench", bench_config, "--out", out});
  // Bounded polling of the real store (another process writes it).
  bool killed = false;
  for (int i = 0; i < 3000 && !killed; ++i) {
    std::this_thread::sleep_for(10ms);
    if (!fs::exists(store_file)) continue;
    procedures::Store store(store_file);
    const auto campaigns = store.campaigns();
    if (!campaigns.empty() && store.trials(campaigns[0].id).size() >= trials) {
      ::kill(first.pid(), SIGKILL);
      killed = true;
    }
  }
  ASSERT_TRUE(killed);
  EXPECT_EQ(first.finish().exit_code, 128 + SIGKILL);
}

TEST(CampaignRun, ResumesAfterSigkillWithoutLosingOrRepeatingATrial) {
  TempDir dir;
  const std::string campaign = source("tests/procedures/campaigns/series.yaml").string();
  const std::string out = (dir.path() / "out").string();
  const fs::path store_file = dir.path() / "out" / "bench.sqlite";
  // The version of the bench that runs it, as it prints it ("bench 0.1.0 (commit ...)\n").
  const std::string printed = test_process::run({BENCH_EXECUTABLE, "--version"}).out;
  ASSERT_THAT(printed, testing::StartsWith("bench "));
  const std::string version = printed.substr(6, printed.size() - 7);
  run_and_kill(campaign, out, 2);
  {
    procedures::Store store(store_file);
    ASSERT_EQ(store.campaigns().size(), 1U);
    EXPECT_EQ(store.campaigns()[0].state, CampaignState::running);
    EXPECT_EQ(store.campaigns()[0].software_version, version);
    ASSERT_LT(store.trials(store.campaigns()[0].id).size(), 4U)
        << "the campaign ended before it was killed";
  }
  // As if an older build had started it: the resume keeps the creator's version and says so.
  const std::string older = "0.0.9 (commit 0123456789ab)";
  test_store::sql_text(store_file, "UPDATE campaigns SET software_version = '" + older + "'");
  const test_process::RunResult second =
      test_process::run({BENCH_EXECUTABLE, "run", campaign, "--bench", bench_config, "--out", out});
  ASSERT_EQ(second.exit_code, 0) << second.err;

  procedures::Store store(store_file);
  ASSERT_EQ(store.campaigns().size(), 1U);  // resumed, not started again
  const std::int64_t id = store.campaigns()[0].id;
  EXPECT_EQ(store.campaign(id)->state, CampaignState::complete);
  std::map<std::string, std::multiset<std::size_t>> seen;
  for (const TrialRecord& t : store.trials(id))
    seen[t.step_name].insert(t.trial_index);
  const std::multiset<std::size_t> each_once{0, 1};
  EXPECT_EQ(seen["cold"], each_once);
  EXPECT_EQ(seen["warm"], each_once);
  EXPECT_EQ(store.campaign(id)->software_version, older);
  bool resumed = false;
  for (const procedures::EventRecord& e : store.events(id)) {
    if (e.kind != "campaign" || !e.message.starts_with("resumed")) continue;
    resumed = true;
    EXPECT_THAT(e.message,
                testing::EndsWith("; by software " + version + " (it started on " + older + ")"));
  }
  EXPECT_TRUE(resumed);
  // Every stored trial has its recording; one interrupted in its window kept its partial log
  // under another name (attempt numbers are never reused).
  for (const TrialRecord& t : store.trials(id))
    EXPECT_TRUE(fs::exists(dir.path() / "out" / "recordings" / t.recording)) << t.recording;
}

// A campaign is its whole text: an include edited between the kill and the restart would merge
// two setups into one "complete" series. The resume is refused naming the edited file, and the
// unfinished run ends in error instead of staying running.
TEST(CampaignRun, RefusesToResumeWhenAnIncludedFileChanged) {
  TempDir dir;
  std::string steps = read_text(source("tests/procedures/campaigns/series.yaml"));
  steps.replace(steps.find("name: series"), 12, "name: included");
  test_text::write_text(dir.path() / "inc.yaml", steps);
  test_text::write_text(dir.path() / "top.yaml", "name: top\nsteps:\n  - include: inc.yaml\n");
  const std::string top = (dir.path() / "top.yaml").string();
  const std::string out = (dir.path() / "out").string();
  run_and_kill(top, out, 1);

  std::string edited = steps;
  for (std::size_t at = edited.find("outer_deg: 90"); at != std::string::npos;
       at = edited.find("outer_deg: 90", at))
    edited.replace(at, 13, "outer_deg: 45");
  test_text::write_text(dir.path() / "inc.yaml", edited);
  const test_process::RunResult second =
      test_process::run({BENCH_EXECUTABLE, "run", top, "--bench", bench_config, "--out", out});
  EXPECT_NE(second.exit_code, 0);
  EXPECT_THAT(second.err, testing::HasSubstr((dir.path() / "inc.yaml").string() + ": changed"));

  procedures::Store store(dir.path() / "out" / "bench.sqlite");
  ASSERT_EQ(store.campaigns().size(), 1U);  // refused, not started again beside it
  const procedures::CampaignRecord c = store.campaigns()[0];
  EXPECT_EQ(c.state, CampaignState::error);
  EXPECT_THAT(c.message, testing::HasSubstr("inc.yaml"));
  for (const TrialRecord& t : store.trials(c.id))
    // Within the table's in-position band (bench.sim.yaml: 0.001 deg); the edit would give 45.
    EXPECT_NEAR(t.truth_heading_deg, 90.0, 1e-3) << "no trial ran with the edited include";
}

TEST(CampaignRun, SigintStopsSafelyWritesTheReportAndLeavesTheCampaignResumable) {
  TempDir dir;
  const std::string campaign = source("tests/procedures/campaigns/series.yaml").string();
  const std::string out = (dir.path() / "out").string();
  const fs::path store_file = dir.path() / "out" / "bench.sqlite";
  test_process::Child run(
      {BENCH_EXECUTABLE, "run", campaign, "--bench", bench_config, "--out", out});
  bool sent = false;
  for (int i = 0; i < 3000 && !sent; ++i) {  // bounded polling of the store, as above
    std::this_thread::sleep_for(10ms);
    if (!fs::exists(store_file)) continue;
    procedures::Store store(store_file);
    const auto campaigns = store.campaigns();
    if (!campaigns.empty() && !store.trials(campaigns[0].id).empty()) {
      ::kill(run.pid(), SIGINT);
      sent = true;
    }
  }
  ASSERT_TRUE(sent);
  const test_process::RunResult r = run.finish();
  EXPECT_EQ(r.exit_code, 130) << r.err;
  EXPECT_NE(r.err.find("interrupted"), std::string::npos) << r.err;
  // What happened, not the durations a campaign stores only when it ends ("0 s in 0 s (0x)").
  EXPECT_NE(r.out.find("interrupted after"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the same command resumes it"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("(0x)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "report.md"));  // what was done, reported
  procedures::Store store(store_file);
  const std::int64_t id = store.campaigns().at(0).id;
  EXPECT_EQ(store.campaign(id)->state, CampaignState::running);
  EXPECT_LT(store.trials(id).size(), 4U);
  bool event = false;
  for (const procedures::EventRecord& e : store.events(id))
    event = event || e.message.starts_with("interrupted");
  EXPECT_TRUE(event);
}

TEST(CampaignRun, DryRunPrintsThePlanAndTouchesNothing) {
  TempDir dir;
  const std::string out = (dir.path() / "out").string();
  const std::string campaign = source("configs/campaigns/paper-all.yaml").string();
  const test_process::RunResult text = test_process::run(
      {BENCH_EXECUTABLE, "run", "--dry-run", campaign, "--bench", bench_config, "--out", out});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("step 1 of 8: temperature"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("step 8 of 8: table3-warm"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("total: 57 trials and records"), std::string::npos) << text.out;
  EXPECT_FALSE(fs::exists(out));

  const test_process::RunResult json =
      test_process::run({BENCH_EXECUTABLE, "run", "--dry-run", "--json", campaign, "--bench",
                         bench_config, "--out", out});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json plan = nlohmann::json::parse(json.out);
  EXPECT_EQ(plan["units"], 57);
  ASSERT_EQ(plan["steps"].size(), 8U);
  EXPECT_EQ(plan["steps"][2]["details"].size(), 6U);  // six cold starts of Table 1
  // On real hardware: 18 cold soaks of 4 h, 18 warm preheats of 30 min, 6 calibration cold
  // starts of 4 h and 12 restarts, the chamber profile: more than four days, as the plan must
  // say.
  EXPECT_GT(plan["estimated_s"].get<double>(), 4.0 * 86400.0);
  EXPECT_FALSE(fs::exists(out));
}

// One runner at a time owns a store: while another holds it (benchd's worker, another `bench
// run`), a run into the same store is refused in one line naming the holder, in this process
// (the runner benchd's worker runs too) and by `bench run`, and nothing is stored.
TEST(CampaignRun, ASecondRunnerOfAStoreIsRefusedNamingTheHolder) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  { const procedures::Store store(out / "bench.sqlite"); }
  const fs::path campaign = dir.path() / "wait.yaml";
  std::ofstream(campaign) << "name: wait\nsteps:\n  - {kind: soak, name: s, wait_stable: false, "
                             "duration_s: 60}\n";
  const std::string holder =
      "(pid " + std::to_string(::getpid()) + " (" + program_invocation_short_name + ") since ";
  {
    const procedures::RunnerLock held(out / "bench.sqlite");
    try {
      run_in_process(campaign, out);
      ADD_FAILURE() << "a second runner ran";
    } catch (const procedures::StoreBusy& e) {
      EXPECT_THAT(e.what(),
                  testing::HasSubstr((out / "bench.sqlite").string() +
                                     ": the store is in use by another campaign runner " + holder));
    }
    const test_process::RunResult r =
        test_process::run({BENCH_EXECUTABLE, "run", campaign.string(), "--bench", bench_config,
                           "--out", out.string()});
    EXPECT_EQ(r.exit_code, 1);
    EXPECT_THAT(r.err,
                testing::HasSubstr("the store is in use by another campaign runner " + holder));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(procedures::Store(out / "bench.sqlite").campaigns().empty());
  }
  // Let go, the store runs the campaign.
  EXPECT_EQ(run_in_process(campaign, out), 1);
}

// A dry run only reads the store of --out: an older one is refused (the run would migrate it)
// and left as it was, byte for byte.
TEST(CampaignRun, DryRunLeavesAnOlderStoreAsItWas) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  fs::copy_file(source("tests/procedures/fixtures/store-v4.sqlite"), out / "bench.sqlite");
  const std::string before = read_text(out / "bench.sqlite");
  const test_process::RunResult r = test_process::run(
      {BENCH_EXECUTABLE, "run", "--dry-run", source("configs/campaigns/paper-table1.yaml").string(),
       "--bench", bench_config, "--out", out.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, testing::HasSubstr("store schema version 4 is older"));
  EXPECT_THAT(r.err, testing::HasSubstr("`bench run` without --dry-run migrates it"));
  EXPECT_TRUE(read_text(out / "bench.sqlite") == before) << "the dry run changed the store";
}

TEST(CampaignRun, BadCampaignIsRefusedBeforeAnythingMoves) {
  TempDir dir;
  const fs::path bad = dir.path() / "bad.yaml";
  std::ofstream(bad) << "name: bad\nsteps:\n  - kind: soak\n    name: hot\n"
                        "    set_point_c: 120\n    duration_s: 60\n";
  const std::string out = (dir.path() / "out").string();
  const test_process::RunResult r = test_process::run(
      {BENCH_EXECUTABLE, "run", bad.string(), "--bench", bench_config, "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad.string() + ":5:steps[0].set_point_c"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));  // no store, no recording: nothing was started
}

TEST(CampaignRun, CampaignNeedingCoefficientsItCannotGetIsRefused) {
  TempDir dir;
  const fs::path campaign = dir.path() / "needs.yaml";
  std::ofstream(campaign)
      << "name: needs\nsteps:\n  - kind: series\n    name: warm\n"
         "    start: warm\n    position: {outer_deg: 0}\n    compensation: [temperature]\n";
  const std::string out = (dir.path() / "out").string();
  const test_process::RunResult r = test_process::run(
      {BENCH_EXECUTABLE, "run", campaign.string(), "--bench", bench_config, "--out", out});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("needs temperature coefficients for IMU SIM-0001"), std::string::npos)
      << r.err;
}

// A campaign whose recordings cannot be written is never reported complete or PASS: it ends in
// error with the reason, and no trial is stored. (DIR/recordings is a file here: root, as CI
// runs, would write through any permission bits.)
TEST(CampaignRun, IsNeverCompleteWhenItsRecordingsCannotBeWritten) {
  TempDir dir;
  std::ofstream(dir.path() / "recordings") << "not a directory\n";
  const fs::path campaign = source("tests/bench/campaigns/daemon-warm.yaml");
  EXPECT_THROW(run_in_process(campaign, dir.path()), std::exception);
  const procedures::Store store(dir.path() / "bench.sqlite");
  ASSERT_EQ(store.campaigns().size(), 1U);
  const procedures::CampaignRecord c = store.campaigns()[0];
  EXPECT_EQ(c.state, CampaignState::error);
  EXPECT_NE(c.message.find("recordings"), std::string::npos) << c.message;
  EXPECT_TRUE(store.trials(c.id).empty());
}

// The suspenders in the runner itself (the daemon's tests run them across processes): a chamber
// that stops answering for a few requests in the middle of the campaign suspends it with the
// interrupted trial recorded as ERROR, and once the chamber has answered for clear_s the trial is
// repeated; the store ends with every trial once and PASS.
TEST(CampaignRun, SuspendsOnADeviceFaultAndRepeatsTheTrial) {
  TempDir dir;
  const fs::path file = source("tests/bench/campaigns/daemon-warm.yaml");
  const devices::config::BenchConfig bench = sim_bench();
  procedures::Store store(dir.path() / "bench.sqlite");
  bench::BenchDevices devices(bench, 0.0);
  bool injected = false;
  std::vector<procedures::RunState> states;
  procedures::CampaignRunner runner(
      devices.bench(), store, procedures::load_campaign(file, bench::bench_setup(bench)),
      dir.path(), [&](const procedures::Progress& p) {
        states.push_back(p.state);
        if (p.units_done == 1 && !injected) {
          devices::sim::Fault silent;
          silent.kind = devices::sim::FaultKind::silent;
          silent.count = 4;  // two reads of three tries each fail, the next one answers
          devices.simulation()->server("chamber")->inject(silent);
          injected = true;
        }
      });
  procedures::SuspendPolicy policy;
  policy.enabled = true;
  policy.clear_s = 20.0;
  policy.probe_s = 2.0;
  runner.set_suspend_policy(policy);
  const std::int64_t id = runner.run();
  ASSERT_TRUE(injected);

  EXPECT_EQ(store.campaign(id)->state, CampaignState::complete);
  std::multiset<std::size_t> indices;
  for (const TrialRecord& t : store.trials(id)) {
    indices.insert(t.trial_index);
    EXPECT_EQ(t.outcome, Outcome::pass) << t.message;
  }
  EXPECT_EQ(indices, (std::multiset<std::size_t>{0, 1, 2}));
  std::vector<std::string> kinds;
  for (const procedures::EventRecord& e : store.events(id)) {
    if (e.kind == "suspend" || e.kind == "resume" ||
        (e.kind == "trial" && e.message.starts_with("ERROR"))) {
      kinds.push_back(e.kind);
    }
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"trial", "suspend", "resume"}));
  EXPECT_NE(std::find(states.begin(), states.end(), procedures::RunState::suspended), states.end());
}

// Every way out of a run still ends the campaign, even when the way out fails too: here the
// recordings folder is a symlink to itself, so creating it fails ("Too many levels of symbolic
// links") and so does every look at a recording in it while the interrupted one is marked.
// (A failure that passes the campaign's validation, as a 300-character step name once did.)
TEST(CampaignRun, EndsInErrorWhenItsWayOutFailsToo) {
  TempDir dir;
  fs::create_symlink("recordings", dir.path() / "recordings");
  const fs::path campaign = source("tests/bench/campaigns/daemon-warm.yaml");
  EXPECT_THROW(run_in_process(campaign, dir.path()), std::exception);
  const procedures::Store store(dir.path() / "bench.sqlite");
  ASSERT_EQ(store.campaigns().size(), 1U);
  const procedures::CampaignRecord c = store.campaigns()[0];
  EXPECT_EQ(c.state, CampaignState::error);
  EXPECT_NE(c.message.find("symbolic links"), std::string::npos) << c.message;
  const std::vector<procedures::EventRecord> events = store.events(c.id);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().kind, "fault");
  EXPECT_TRUE(store.trials(c.id).empty());
}

// Free space is a suspender. The seam is the suspenders' own reserve (min_free_bytes: what is
// kept free beyond the recordings), set above what the data folder really has: the first trial does
// not start, the campaign suspends with that cause, and once space "returns" (the reserve lowered,
// as a technician's clean-up would) it goes on and completes with every trial once.
TEST(CampaignRun, SuspendsWhileTheDataFolderIsShortOfSpaceAndResumesWhenItReturns) {
  TempDir dir;
  const fs::path file = source("tests/bench/campaigns/daemon-warm.yaml");
  const devices::config::BenchConfig bench = sim_bench();
  procedures::Store store(dir.path() / "bench.sqlite");
  bench::BenchDevices devices(bench, 0.0);
  procedures::SuspendPolicy policy;
  policy.enabled = true;
  policy.clear_s = 20.0;
  policy.probe_s = 2.0;
  policy.min_free_bytes = fs::space(dir.path()).available + (std::uint64_t{1} << 30);
  std::string cause;
  procedures::CampaignRunner* self = nullptr;
  procedures::CampaignRunner runner(
      devices.bench(), store, procedures::load_campaign(file, bench::bench_setup(bench)),
      dir.path(), [&](const procedures::Progress& p) {
        if (p.state == procedures::RunState::suspended && cause.empty()) {
          cause = p.suspension;
          policy.min_free_bytes = 0;
          self->set_suspend_policy(policy);
        }
      });
  self = &runner;
  runner.set_suspend_policy(policy);
  const std::int64_t id = runner.run();

  EXPECT_NE(cause.find("too little free space in " + dir.path().string()), std::string::npos)
      << cause;
  EXPECT_NE(cause.find("warm trial 1 of 3 needs"), std::string::npos) << cause;
  EXPECT_EQ(store.campaign(id)->state, CampaignState::complete);
  ASSERT_EQ(store.trials(id).size(), 3U);
  for (const TrialRecord& t : store.trials(id))
    EXPECT_EQ(t.outcome, Outcome::pass) << t.message;
  std::vector<std::string> kinds;
  for (const procedures::EventRecord& e : store.events(id)) {
    if (e.kind == "suspend" || e.kind == "resume") kinds.push_back(e.kind);
  }
  EXPECT_EQ(kinds, (std::vector<std::string>{"suspend", "resume"}));
}

// Without suspenders (bench run) too little free space ends the campaign in error before the
// trial starts, with the cause stored: never a recording cut short by a full disk.
TEST(CampaignRun, EndsInErrorBeforeATrialWhenTheDataFolderIsShortOfSpace) {
  TempDir dir;
  const fs::path file = source("tests/bench/campaigns/daemon-warm.yaml");
  const devices::config::BenchConfig bench = sim_bench();
  procedures::Store store(dir.path() / "bench.sqlite");
  bench::BenchDevices devices(bench, 0.0);
  procedures::CampaignRunner runner(devices.bench(), store,
                                    procedures::load_campaign(file, bench::bench_setup(bench)),
                                    dir.path());
  procedures::SuspendPolicy policy;  // disabled, as bench run has it
  policy.min_free_bytes = fs::space(dir.path()).available + (std::uint64_t{1} << 30);
  runner.set_suspend_policy(policy);
  EXPECT_THROW(runner.run(), procedures::DiskSpaceError);
  const procedures::CampaignRecord c = *store.campaign(runner.campaign_id());
  EXPECT_EQ(c.state, CampaignState::error);
  EXPECT_NE(c.message.find("too little free space"), std::string::npos) << c.message;
  EXPECT_FALSE(fs::exists(dir.path() / "recordings"));
}

// `bench run` into a 20 MB data folder (a tmpfs of its own; skipped where mounts are not
// permitted): the campaign ends in error before a recording is cut short, and the command says
// why, as the store does.
TEST(CampaignRun, BenchRunOnASmallDiskPrintsTheRealCause) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  fs::create_directories(out);
  if (::mount("tmpfs", out.c_str(), "tmpfs", 0, "size=20m") != 0) {
    GTEST_SKIP() << "mounting a tmpfs is not permitted here";
  }
  const test_process::RunResult r =
      test_process::run({BENCH_EXECUTABLE, "run", source("tests/bench/campaigns/daemon-warm.yaml"),
                         "--bench", bench_config, "--out", out.string()});
  std::string message;
  {
    const procedures::Store store(out / "bench.sqlite");
    message = store.campaigns().at(0).message;
    EXPECT_EQ(store.campaigns().at(0).state, CampaignState::error);
  }
  ::umount2(out.c_str(), MNT_DETACH);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("bench: too little free space in " + out.string()), std::string::npos)
      << r.err;
  EXPECT_NE(message.find("too little free space in " + out.string()), std::string::npos) << message;
}

// A run that fails and then cannot write its report either: `bench run` says the report could
// not be written, then prints the cause that ended the run (the last line, as the store has it),
// not only the report's error.
TEST(CampaignRun, BenchRunPrintsTheRealCauseWhenTheReportFailsToo) {
  TempDir dir;
  const fs::path out = dir.path() / "out";
  fs::create_directories(out / "report.json");  // a folder where the report's file goes
  fs::create_symlink("recordings", out / "recordings");
  const test_process::RunResult r =
      test_process::run({BENCH_EXECUTABLE, "run", source("tests/bench/campaigns/daemon-warm.yaml"),
                         "--bench", bench_config, "--out", out.string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("bench: no report: "), std::string::npos) << r.err;
  const std::string last = r.err.substr(r.err.rfind('\n', r.err.size() - 2) + 1);
  EXPECT_NE(last.find("symbolic links"), std::string::npos) << r.err;
  const procedures::Store store(out / "bench.sqlite");
  EXPECT_EQ(store.campaigns().at(0).state, CampaignState::error);
}

// The estimate: a 60 s warm window at 200 Hz in FD framing is 12001 samples of at most 113
// bytes (docs/running-campaigns.md "Free space"); the simulator's own log of it is smaller.
TEST(CampaignRun, EstimatesARecordingFromTheRateTheFramingAndTheWindow) {
  const procedures::BenchSetup bench = bench::bench_setup(sim_bench());
  const procedures::Campaign c =
      procedures::load_campaign(source("tests/bench/campaigns/daemon-warm.yaml"), bench);
  EXPECT_EQ(procedures::recording_bytes(c.steps.at(0), bench), 12001U * 113U);
  TempDir dir;
  run_in_process(source("tests/bench/campaigns/daemon-warm.yaml"), dir.path());
  const std::uintmax_t written = fs::file_size(dir.path() / "recordings" / "c1-warm-001-a1.log");
  EXPECT_LE(written, procedures::recording_bytes(c.steps.at(0), bench));
  EXPECT_GT(written, procedures::recording_bytes(c.steps.at(0), bench) / 2);
}

// `bench run` and benchd run a campaign through one CampaignSession: it runs the campaign on the
// bench it opened and writes the report of that campaign, read from the store, where asked.
TEST(CampaignSession, RunsOneCampaignAndWritesItsReport) {
  TempDir dir;
  const bench::SessionBench bench = bench::session_bench(sim_bench());
  procedures::Store store(dir.path() / "bench.sqlite");
  bench::CampaignSession session(bench, 0.0);
  procedures::CampaignRunner& runner = session.start(
      store,
      procedures::load_campaign(source("tests/bench/campaigns/daemon-warm.yaml"), bench.setup),
      dir.path(), {});
  EXPECT_THROW(session.start(store, runner.campaign(), dir.path(), {}), std::logic_error);
  const std::int64_t id = runner.run();
  EXPECT_EQ(store.campaign(id)->software_version, bench::version_text());
  const reports::CampaignReport report = session.write_report(store, dir.path() / "report");
  EXPECT_EQ(report.campaign.id, id);
  EXPECT_EQ(report.campaign.state, CampaignState::complete) << report.campaign.message;
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "report" / "report.md"));
  EXPECT_TRUE(fs::is_regular_file(dir.path() / "report" / "report.json"));
}

// What a status display reads of a window being recorded: while a sample sink is set, the
// accelerometer error of the last half second's samples (their mean specific force less what
// the IMU senses at rest at the turntable's attitude, as the monitor log reckons its minutes);
// nothing while none is set.
TEST(BenchReadings, GiveTheAccelerometerErrorOfTheSamplesBeingRecorded) {
  bench::BenchDevices devices(sim_bench(), 0.0);
  procedures::Bench& bench = devices.bench();
  bench.start();
  bench.move_to(procedures::Position{});
  bench.set_imu_power(true);
  bench.hold(1.0);
  procedures::BenchReadings r = bench.readings();
  EXPECT_FALSE(r.recording);
  EXPECT_TRUE(r.window_accel_error_mps2.array().isNaN().all());

  std::vector<alignment::ImuSample> last;
  bench.set_sink([&last](std::span<const alignment::ImuSample> samples) {
    last.assign(samples.begin(), samples.end());
  });
  bench.hold(2.0);
  r = bench.readings();
  EXPECT_TRUE(r.recording);
  ASSERT_FALSE(last.empty());
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  for (const alignment::ImuSample& s : last)
    dv += s.dv;
  const double span_s = static_cast<double>(last.size()) / bench.config().imu.rate_hz;
  const Eigen::Vector3d expected = dv / span_s - bench.rest_specific_force_b();
  for (Eigen::Index i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.window_accel_error_mps2[i], expected[i], 1e-12) << i;
    // A cold IMU just switched on, level: its whole warm-up transient (0.29, 0.22, 0.44 mg on x,
    // y, z, docs/imu-model.md, within its 4 % spread), a turn-on bias of 20 micro-g (1-sigma)
    // and up to 60 micro-g of scale factor and misalignment: under 0.6 mg (seed 1: -0.32, 0.28,
    // -0.40 mg). A unit slip (m/s^2 for mg, or g) would be 10 times off or more.
    EXPECT_LT(std::abs(r.window_accel_error_mps2[i]), 1e-3 * alignment::g0) << i;
  }

  bench.set_sink({});
  r = bench.readings();
  EXPECT_FALSE(r.recording);
  EXPECT_TRUE(r.window_accel_error_mps2.array().isNaN().all());
  bench.safe_stop();
}

// On the in-process simulation's virtual clock a device never times out because the host is
// busy. Here the turntable's simulator thread stalls 1 s (real time) on each of three requests
// in a row, five times its configured 200 ms response timeout, while the bench clock stands
// still: a host that leaves the thread unscheduled that long. The campaign completes, no fault.
TEST(CampaignRun, ASimulatedDeviceNeverTimesOutBecauseTheHostIsBusy) {
  TempDir dir;
  const fs::path file = source("tests/bench/campaigns/daemon-warm.yaml");
  const devices::config::BenchConfig bench = sim_bench();
  ASSERT_EQ(bench.turntable->options.transport.response_timeout, 200ms);
  procedures::Store store(dir.path() / "bench.sqlite");
  bench::BenchDevices devices(bench, 0.0);
  bool injected = false;
  procedures::CampaignRunner runner(devices.bench(), store,
                                    procedures::load_campaign(file, bench::bench_setup(bench)),
                                    dir.path(), [&](const procedures::Progress& p) {
                                      if (p.units_done == 1 && !injected) {
                                        devices::sim::Fault stall;
                                        stall.kind = devices::sim::FaultKind::late;
                                        stall.delay = 1000ms;
                                        stall.count = 3;  // every try of one read
                                        devices.simulation()->server("turntable")->inject(stall);
                                        injected = true;
                                      }
                                    });
  const std::int64_t id = runner.run();
  ASSERT_TRUE(injected);
  EXPECT_EQ(devices.simulation()->server("turntable")->fault().kind, devices::sim::FaultKind::none);
  EXPECT_EQ(store.campaign(id)->state, CampaignState::complete) << store.campaign(id)->message;
  EXPECT_EQ(store.trials(id).size(), 3U);
}

}  // namespace
