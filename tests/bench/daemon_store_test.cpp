// benchd and the ground it stands on: it refuses to start on a store it cannot use (read-only,
// corrupt), a data folder short of space suspends its campaign until space returns, a store
// that fails under a running campaign stops the queue (said in the status, submissions refused),
// and a campaign whose way out fails still ends in error with the store and the queue agreeing.
// The data folder of the disk tests is a small tmpfs of its own; where mounts are not permitted
// they skip (procedures/campaign_run_test.cpp covers the suspender through the runner's reserve).
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/mount.h>

#include "bench/daemon/queue.hpp"
#include "procedures/store.hpp"
#include "tests/bench/daemon_fixture.hpp"
#include "tests/store_files.hpp"

namespace {

using namespace daemon_test;
using testing::HasSubstr;

const std::string campaign = source_dir + "/tests/bench/campaigns/daemon-warm.yaml";

class BenchdStore : public BenchdFixture {
 protected:
  void TearDown() override {
    benchd_.reset();
    devsim_.reset();
    if (mounted_) ::umount2(data().c_str(), MNT_DETACH);
    BenchdFixture::TearDown();
  }

  fs::path data() const { return dir_ / "data"; }

  // DATA_DIR on a tmpfs of `megabytes`; false where this process may not mount.
  bool mount_data(int megabytes) {
    fs::create_directories(data());
    const std::string options = "size=" + std::to_string(megabytes) + "m";
    mounted_ = ::mount("tmpfs", data().c_str(), "tmpfs", 0, options.c_str()) == 0;
    return mounted_;
  }

  // benchd on `config` must refuse to start: exit status 1 and one line naming the store and
  // `what`.
  void expect_refused(const fs::path& config, const std::string& what) {
    test_process::Child benchd({BENCHD_EXECUTABLE, "--config", config.string()});
    const std::optional<std::string> line = benchd.read_line(20s);
    const test_process::RunResult r = benchd.finish(line ? SIGTERM : 0);
    EXPECT_FALSE(line) << "benchd started: " << *line;
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("benchd: " + (data() / "bench.sqlite").string() + ": "));
    EXPECT_THAT(r.err, HasSubstr(what));
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }

  bool mounted_ = false;
};

// The queue lives in the store's file, on its connection: a restarted daemon reads it back in
// submission order, with each entry's state, campaign and message.
TEST(DaemonQueue, KeepsTheQueueInSubmissionOrderAcrossReopening) {
  const fs::path dir = fs::path(testing::TempDir()) / "daemon_queue";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "bench.sqlite";
  std::int64_t campaign_id = 0;
  std::int64_t first = 0;
  std::int64_t second = 0;
  {
    procedures::Store store(file);
    bench::daemon::Queue queue(store);
    first = queue.enqueue("/lab/a.yaml", "name: a\n", "a");
    second = queue.enqueue("/lab/b.yaml", "name: b\n", "b");
    procedures::CampaignRecord record;
    record.name = "a";
    campaign_id = store.create_campaign(record, {});
    queue.set_state(first, bench::daemon::QueueState::running, campaign_id, "");
  }
  procedures::Store store(file);  // what a restarted daemon reads
  bench::daemon::Queue queue(store);
  const std::vector<bench::daemon::QueueEntry> entries = queue.entries();
  ASSERT_EQ(entries.size(), 2U);
  EXPECT_EQ(entries[0].id, first);
  EXPECT_EQ(entries[0].state, bench::daemon::QueueState::running);
  EXPECT_EQ(entries[0].campaign_id, campaign_id);
  EXPECT_EQ(entries[0].text, "") << "the listing reads no texts";
  EXPECT_EQ(queue.text(first), "name: a\n");
  EXPECT_EQ(entries[1].id, second);
  EXPECT_EQ(entries[1].state, bench::daemon::QueueState::queued);
  EXPECT_EQ(entries[1].campaign_id, 0);
  queue.set_state(second, bench::daemon::QueueState::finished, 0, "the file changed");
  EXPECT_EQ(queue.entries()[1].message, "the file changed");
  EXPECT_EQ(queue.text(second), "") << "a finished entry keeps no texts";
  EXPECT_EQ(queue.text(first), "name: a\n");
  // Its starts are counted until its campaign runs.
  EXPECT_EQ(queue.count_start(first), 1);
  EXPECT_EQ(queue.count_start(first), 2);
  EXPECT_EQ(queue.entry(first)->starts, 2);
  queue.clear_starts(first);
  EXPECT_EQ(queue.entry(first)->starts, 0);
  EXPECT_EQ(queue.waiting(), 1U);
  EXPECT_THROW(queue.set_state(99, bench::daemon::QueueState::finished, 0, ""), std::runtime_error);
  fs::remove_all(dir);
}

// A queue of schema version 7 (migration 3's table) is migrated: its entries kept, a finished
// one without its texts, and the `reporting` state and the count of starts there.
TEST(DaemonQueue, MigratesAVersion7QueueDroppingTheTextsOfFinishedEntries) {
  const fs::path dir = fs::path(testing::TempDir()) / "daemon_queue_v7";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "bench.sqlite";
  {
    procedures::Store store(file);
    // Nor any column of the versions after it.
    store.database().exec(test_store::drop_columns_after(7));
    store.database().exec(R"sql(
DROP TABLE queue;
CREATE TABLE queue (
  id INTEGER PRIMARY KEY,
  file TEXT NOT NULL,
  text TEXT NOT NULL,
  name TEXT NOT NULL,
  submitted_utc TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('queued', 'running', 'finished')),
  campaign_id INTEGER REFERENCES campaigns (id),
  message TEXT NOT NULL
) STRICT;
INSERT INTO queue VALUES (1, '/lab/a.yaml', '{"/lab/a.yaml": "name: a"}', 'a', 'T', 'finished',
                          NULL, 'cancelled through the API');
INSERT INTO queue VALUES (2, '/lab/b.yaml', '{"/lab/b.yaml": "name: b"}', 'b', 'T', 'queued',
                          NULL, '');
PRAGMA user_version = 7;)sql");
  }
  procedures::Store store(file);
  bench::daemon::Queue queue(store);
  const std::vector<bench::daemon::QueueEntry> entries = queue.entries();
  ASSERT_EQ(entries.size(), 2U);
  EXPECT_EQ(entries[0].message, "cancelled through the API");
  EXPECT_EQ(queue.text(1), "");
  EXPECT_EQ(queue.text(2), "{\"/lab/b.yaml\": \"name: b\"}");
  EXPECT_EQ(entries[1].starts, 0);
  queue.set_state(2, bench::daemon::QueueState::reporting, 0, "");
  EXPECT_EQ(queue.entry(2)->state, bench::daemon::QueueState::reporting);
  EXPECT_EQ(queue.text(2), "") << "its campaign has ended: the texts go";
  fs::remove_all(dir);
}

// The worker starts an entry and the API cancels it on connections of their own: racing for the
// same queued entries, each entry is taken by one of them only, and it ends in the winner's state.
TEST(DaemonQueue, AnEntryIsEitherStartedOrCancelledNeverBoth) {
  const fs::path dir = fs::path(testing::TempDir()) / "daemon_queue_take";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "bench.sqlite";
  using bench::daemon::QueueState;
  constexpr int entries = 40;
  {
    procedures::Store store(file);
    bench::daemon::Queue queue(store);
    for (int i = 0; i < entries; ++i)
      queue.enqueue("/lab/c.yaml", "name: c\n", "c");
    // Taken once: the second take, on the same state, changes nothing.
    EXPECT_TRUE(queue.take(1, QueueState::queued, QueueState::running, 0, ""));
    EXPECT_FALSE(queue.take(1, QueueState::queued, QueueState::finished, 0, "cancelled"));
    EXPECT_FALSE(queue.take(99, QueueState::queued, QueueState::finished, 0, "cancelled"));
    EXPECT_EQ(queue.entries()[0].state, QueueState::running);
    EXPECT_EQ(queue.entries()[0].message, "");
  }
  std::vector<int> started;
  std::vector<int> cancelled;
  const auto race = [&file](QueueState to, const std::string& message, std::vector<int>& won) {
    procedures::Store store(file);
    bench::daemon::Queue queue(store);
    for (int id = 2; id <= entries; ++id) {
      if (queue.take(id, QueueState::queued, to, 0, message)) won.push_back(id);
    }
  };
  std::thread worker(race, QueueState::running, "", std::ref(started));
  std::thread api(race, QueueState::finished, "cancelled through the API", std::ref(cancelled));
  worker.join();
  api.join();
  EXPECT_EQ(started.size() + cancelled.size(), static_cast<std::size_t>(entries - 1));
  procedures::Store store(file);
  for (const bench::daemon::QueueEntry& e : bench::daemon::Queue(store).entries()) {
    if (e.id == 1) continue;
    const bool was_started = std::count(started.begin(), started.end(), e.id) == 1;
    const bool was_cancelled = std::count(cancelled.begin(), cancelled.end(), e.id) == 1;
    EXPECT_NE(was_started, was_cancelled) << "entry " << e.id;
    EXPECT_EQ(e.state, was_started ? QueueState::running : QueueState::finished) << e.id;
    EXPECT_EQ(e.message, was_started ? "" : "cancelled through the API") << e.id;
  }
  fs::remove_all(dir);
}

// A store with a page gone bad is refused at start, not met by every campaign at night.
TEST_F(BenchdStore, RefusesToStartOnACorruptStore) {
  const fs::path config = daemon_config(source_dir + "/configs/bench.sim.yaml");
  fs::create_directories(data());
  {
    procedures::Store store(data() / "bench.sqlite");
    for (int i = 0; i < 40; ++i)
      bench::daemon::Queue(store).enqueue("/lab/c" + std::to_string(i) + ".yaml",
                                          std::string(200, 'x'), "c");
  }
  test_store::corrupt_table_page(data() / "bench.sqlite", "queue");
  expect_refused(config, "the store is corrupt");
}

// A store it cannot write is refused at start, not by every submission later.
TEST_F(BenchdStore, RefusesToStartOnAReadOnlyStore) {
  const fs::path config = daemon_config(source_dir + "/configs/bench.sim.yaml");
  fs::create_directories(data());
  { const procedures::Store store(data() / "bench.sqlite"); }
  const test_store::ReadOnlyFile read_only(data() / "bench.sqlite");
  if (!read_only.ok()) GTEST_SKIP() << "this filesystem cannot make a file read-only for root";
  expect_refused(config, "read-only");
}

// The data folder filling up during a campaign (another program's file) suspends it with that
// cause before a recording is cut short; once the file is gone the campaign resumes by itself
// and ends with every trial once.
TEST_F(BenchdStore, SuspendsOnAFullDataFolderAndResumesWhenSpaceReturns) {
  // 40 MB: a 16 MiB reserve (suspend.min_free_mb) and a trial's 1.4 MB recording fit with room
  // to spare.
  if (!mount_data(40)) GTEST_SKIP() << "mounting a tmpfs is not permitted here";
  start_devsim();
  start_benchd(daemon_config(devsim_bench().string(),
                             "time_scale: " + std::to_string(time_scale_) +
                                 "\nsuspend: {clear_s: 20, probe_s: 2, min_free_mb: 16}\n"));
  const json submitted = call(submit_request(campaign));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  wait_status([](const json& s) { return at_trial(s, 1); }, 60s);
  // Leave 8 MB: less than the reserve.
  const std::uintmax_t fill = fs::space(data()).available - 8'000'000;
  {
    std::ofstream filler(data() / "filler", std::ios::binary);
    const std::string block(1 << 20, '\0');
    for (std::uintmax_t written = 0; written < fill; written += block.size())
      filler.write(block.data(), static_cast<std::streamsize>(
                                     std::min<std::uintmax_t>(block.size(), fill - written)));
  }
  const json suspended = wait_status([](const json& s) { return s["state"] == "suspended"; }, 60s);
  EXPECT_THAT(suspended["suspension"]["cause"].get<std::string>(),
              HasSubstr("too little free space in " + data().string()));
  fs::remove(data() / "filler");

  const json entry = wait_finished(submitted["queue_id"], 120s);
  EXPECT_EQ(entry["outcome"], "complete") << entry.dump();
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  expect_every_trial_once(results, 3);
  const int suspend = find_event(results, "suspend", "made safe");
  ASSERT_GE(suspend, 0) << results["events"].dump(1);
  EXPECT_GT(find_event(results, "resume", "clear", suspend), suspend);
}

// The store failing under a running campaign (its files made immutable: every write fails, as
// on a dying disk) ends the campaign and stops the queue: the status says so, in JSON and for
// people, and a submission is refused with the reason instead of being queued to never run.
TEST_F(BenchdStore, StopsItsQueueAndSaysSoWhenItsStoreCannotBeWritten) {
  start_devsim();
  start_benchd(devsim_daemon_config());
  const json submitted = call(submit_request(campaign));
  ASSERT_TRUE(submitted["ok"]) << submitted.dump();
  wait_status([](const json& s) { return at_trial(s, 1); }, 60s);
  const test_store::ReadOnlyFile store(data() / "bench.sqlite");
  const test_store::ReadOnlyFile log(data() / "bench.sqlite-wal");
  if (!store.immutable() || !log.immutable()) GTEST_SKIP() << "no immutable files here";

  const json stopped = wait_status([](const json& s) { return s["state"] == "stopped"; }, 60s);
  const std::string why = stopped.value("queue_stopped", "");
  EXPECT_THAT(why, HasSubstr((data() / "bench.sqlite").string())) << stopped.dump();
  const json refused = call(submit_request(campaign));
  EXPECT_FALSE(refused["ok"]) << refused.dump();
  EXPECT_THAT(refused.value("error", ""), HasSubstr("the campaign queue stopped"));
  const test_process::RunResult status =
      test_process::run({BENCH_EXECUTABLE, "status", "--socket", address_.socket});
  EXPECT_THAT(status.out, HasSubstr("the campaign queue stopped: " + why)) << status.out;
  EXPECT_THAT(status.out, HasSubstr("submissions are refused"));
}

// A campaign that fails past its validation, with a way out that fails too (a 300-character
// step name: its recording's name is too long for the filesystem), ends in error, and the store
// and the queue agree. (A daemon that limits names at load refuses it at submission instead.)
TEST_F(BenchdStore, ACampaignThatFailsOnItsWayOutEndsInErrorInStoreAndQueue) {
  const fs::path file = dir_ / "long-name.yaml";
  const std::string name(300, 'n');
  test_text::write_text(file, "name: long-name\nsteps:\n  - kind: series\n    name: " + name +
                                  "\n    start: warm\n    positions: [{outer_deg: 0}]\n"
                                  "    align: {duration_s: 60, coarse_s: 20}\n"
                                  "    preheat_s: 60\n");
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  const json submitted = call(submit_request(file.string()));
  if (!submitted["ok"]) {
    EXPECT_THAT(submitted.value("error", ""), HasSubstr("name")) << submitted.dump();
    return;
  }
  const json entry = wait_finished(submitted["queue_id"], 60s);
  EXPECT_EQ(entry["outcome"], "error") << entry.dump();
  EXPECT_THAT(entry["message"].get<std::string>(), HasSubstr("File name too long"));
  const json results = call({{"call", "results"}, {"campaign_id", entry["campaign_id"]}});
  EXPECT_EQ(results["state"], "error") << results.dump();
  EXPECT_THAT(results.dump(), HasSubstr("File name too long"));
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

}  // namespace
