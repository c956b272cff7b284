// The control API's request handling (ControlApi::handle), as benchd's API server calls it for
// each line: every byte string, one request line at a time, over TCP with the token configured,
// each answered (a submission, once validated on the API's validator thread) before the next.
// handle() promises never to throw, so any exception is a finding; the reply must be JSON.
//
// The store is a real SQLite file in the scratch folder, made once. The worker is not started:
// submitted campaigns stay queued. A submission carries its campaign's texts ("files"), as
// `bench submit` sends them: the daemon reads no file for its caller.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "bench/daemon/campaign_worker.hpp"
#include "bench/daemon/control_api.hpp"
#include "bench/daemon/daemon_config.hpp"
#include "devices/config/bench_config.hpp"
#include "tests/fuzz/fuzz_support.hpp"

namespace {

struct Daemon {
  asio::io_context io;
  // run_one() waits for a validated submission's reply instead of returning at once.
  asio::executor_work_guard<asio::io_context::executor_type> work = asio::make_work_guard(io);
  bench::daemon::DaemonConfig config;
  devices::config::BenchConfig bench;
  std::unique_ptr<bench::daemon::CampaignWorker> worker;
  std::unique_ptr<bench::daemon::ControlApi> api;

  Daemon() {
    // The refusals are logged; a log line per input would be most of the run's time.
    spdlog::set_level(spdlog::level::off);
    config.data_dir = fuzz::scratch_dir() / "data";
    std::filesystem::create_directories(config.data_dir);
    config.tcp = bench::daemon::TcpConfig{"127.0.0.1", 0, "fuzz-token"};
    bench = devices::config::load_bench_config(fuzz::source_dir() / "configs/bench.sim.yaml");
    worker = std::make_unique<bench::daemon::CampaignWorker>(config, bench);
    api = std::make_unique<bench::daemon::ControlApi>(io, config, bench, *worker);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Daemon daemon;
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  // The server's framing: lines end at '\n', a '\r' before it is dropped.
  while (!rest.empty()) {
    const std::size_t end = rest.find('\n');
    std::string_view line = rest.substr(0, end);
    rest = end == std::string_view::npos ? std::string_view() : rest.substr(end + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::optional<std::string> reply;
    daemon.api->handle(line, /*over_tcp=*/true, [&](std::string r) { reply = std::move(r); });
    while (!reply)
      daemon.io.run_one();
    // Every reply is one JSON object with "ok" (docs/daemon.md); parse() throws otherwise.
    const nlohmann::json parsed = nlohmann::json::parse(*reply);
    if (!parsed.is_object() || !parsed.contains("ok")) __builtin_trap();
  }
  return 0;
}
