// Hostile and odd text at the daemon's and the command line's doors: bytes that are not UTF-8 in
// a request, a campaign file or the store itself, and a NUL inside a path. Each gets one error
// naming where it is, and benchd answers the next call.
#include <chrono>
#include <filesystem>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/daemon/queue.hpp"
#include "devices/text.hpp"
#include "procedures/store.hpp"
#include "tests/bench/daemon_fixture.hpp"

namespace {

using namespace daemon_test;
using testing::HasSubstr;

using BenchdText = BenchdFixture;

// The finding: `{"x":"\xff"}` made the reply's dump() throw outside the handler's try block, and
// benchd exited.
TEST_F(BenchdText, InvalidUtf8InARequestGetsAnErrorAndTheDaemonAnswersOn) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  for (const std::string line : {"{\"x\":\"\xFF\"}", "{\"call\":\"list\",\"x\":\"caf\xE9\"}",
                                 "\xC0\xAF", "{\"call\":\"status\"}\xED\xA0\x80"}) {
    const std::string reply = raw_call(line);
    EXPECT_FALSE(devices::find_text_fault(reply)) << "the reply is not UTF-8: " << reply;
    const json r = json::parse(reply);
    EXPECT_FALSE(r["ok"]);
    EXPECT_THAT(r["error"].get<std::string>(), HasSubstr("invalid UTF-8 byte 0x"));
  }
  EXPECT_THAT(json::parse(raw_call("{\"x\":\"\xFF\"}"))["error"].get<std::string>(),
              HasSubstr("the request holds an invalid UTF-8 byte 0xff at byte offset 6"));
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
  EXPECT_TRUE(call({{"call", "list"}})["queue"].empty());
}

// "\u0000" is valid JSON, but the system would read the path only up to it: another file.
TEST_F(BenchdText, SubmitRefusesAPathWithANulInIt) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  const std::string file = (dir_ / "c.yaml").string();
  test_text::write_text(file, "name: c\nsteps:\n  - {kind: soak, name: wait, duration_s: 1}\n");
  const json r = call({{"call", "submit"}, {"file", file + std::string(1, '\0') + ".txt"}});
  EXPECT_FALSE(r["ok"]);
  EXPECT_THAT(r["error"].get<std::string>(),
              HasSubstr("\"file\" \"" + file + "\\u0000.txt\" holds a NUL byte at byte offset " +
                        std::to_string(file.size())));
  EXPECT_TRUE(call({{"call", "list"}})["queue"].empty());
}

// A lab editor's Latin-1 step name, sent with `bench submit`: refused with the file's line and
// the byte's offset, nothing queued, and the daemon still answers.
TEST_F(BenchdText, SubmitRefusesALatin1StepNameWithItsLineAndOffset) {
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  const fs::path file = dir_ / "latin1.yaml";
  test_text::write_text(file, "name: c\nsteps:\n  - kind: soak\n    name: \xE9tape\n");
  const test_process::RunResult r =
      test_process::run({BENCH_EXECUTABLE, "submit", "--socket", address_.socket, file.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err,
              HasSubstr(file.string() + ":line 4: an invalid UTF-8 byte 0xe9 at byte offset 40"));
  EXPECT_FALSE(devices::find_text_fault(r.err)) << r.err;
  EXPECT_TRUE(call({{"call", "list"}})["queue"].empty());
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// A store written before text was checked holds invalid bytes in a queue entry's name and
// message: `bench list` used to kill the daemon, on every restart. It answers, the bytes shown as
// U+FFFD.
TEST_F(BenchdText, ListAnswersWhenTheStoreHoldsInvalidUtf8) {
  fs::create_directories(dir_ / "data");
  {
    procedures::Store store(dir_ / "data" / "bench.sqlite");
    bench::daemon::Queue(store).enqueue((dir_ / "gone-\xE9.yaml").string(), "name: caf\xE9\n",
                                        "caf\xE9");
  }
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"));
  // The entry's file is gone: the queue refuses it, storing a message that quotes its path.
  const json entry = wait_finished(1, 30s);
  EXPECT_EQ(entry["campaign"], "caf\xEF\xBF\xBD");
  for (const bool as_json : {false, true}) {
    std::vector<std::string> args{BENCH_EXECUTABLE, "list", "--socket", address_.socket};
    if (as_json) args.emplace_back("--json");
    const test_process::RunResult r = test_process::run(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("caf\xEF\xBF\xBD"));
    EXPECT_FALSE(devices::find_text_fault(r.out)) << r.out;
  }
  EXPECT_EQ(call({{"call", "status"}})["state"], "idle");
}

// `bench run` with a Latin-1 `table:` ran the whole campaign and then lost report.json; it is
// refused at load, before the store is created.
TEST_F(BenchdText, BenchRunRefusesALatin1TableBeforeItRuns) {
  const fs::path file = dir_ / "table.yaml";
  test_text::write_text(file,
                        "name: c\nsteps:\n  - kind: series\n    name: s\n"
                        "    table: Tabla 2, posici\xF3n 90\n    start: warm\n"
                        "    position: {outer_deg: 90}\n");
  const fs::path out = dir_ / "out";
  const test_process::RunResult r =
      test_process::run({BENCH_EXECUTABLE, "run", file.string(), "--bench",
                         source_dir + "/configs/bench.sim.yaml", "--out", out.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr(file.string() + ":line 5: an invalid UTF-8 byte 0xf3"));
  EXPECT_FALSE(fs::exists(out / "bench.sqlite"));
}

}  // namespace
