// The control API's server in this process, where the test can take its descriptors away: an
// accept that fails for want of a descriptor (EMFILE) must not spin the event loop.
#include "bench/daemon/api_server.hpp"

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <asio/executor_work_guard.hpp>
#include <asio/io_context.hpp>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>
#include <unistd.h>

#include "bench/daemon/campaign_worker.hpp"
#include "bench/daemon/control_api.hpp"
#include "bench/daemon/daemon_config.hpp"
#include "devices/config/bench_config.hpp"
#include "tests/bench/daemon_fixture.hpp"
#include "tests/text.hpp"

namespace {

using namespace daemon_test;

// The CPU time this process has used [s].
double cpu_s() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

TEST(ApiServer, BacksOffInsteadOfSpinningWhenOutOfDescriptors) {
  const fs::path dir = fs::temp_directory_path() / ("api-server-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  test_text::write_text(dir / "benchd.yaml",
                        "bench: " + source_dir + "/configs/bench.sim.yaml\ndata_dir: data\n");
  {
    const bench::daemon::DaemonConfig config =
        bench::daemon::load_daemon_config(dir / "benchd.yaml", FD_SETSIZE);
    const devices::config::BenchConfig bench = devices::config::load_bench_config(config.bench);
    fs::create_directories(config.data_dir);
    asio::io_context io;
    bench::daemon::CampaignWorker worker(config, bench);
    bench::daemon::ControlApi api(io, config, bench, worker);
    bench::daemon::ApiServer server(io, config, api);
    std::thread loop([&io] { io.run(); });

    // Every descriptor taken but the client's own, which exists before the limit is lowered.
    RawClient client(config.socket.string());
    ASSERT_TRUE(client.connected());
    ASSERT_TRUE(client.request({{"call", "status"}}, 5s)["ok"]);
    rlimit saved{};
    ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &saved), 0);
    rlimit low = saved;
    low.rlim_cur = 256;
    ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &low), 0);
    std::vector<int> taken;
    for (int fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC); fd >= 0;
         fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC)) {
      taken.push_back(fd);
    }
    ASSERT_EQ(errno, EMFILE);
    // The one descriptor left for the connection is freed only after it is made: the server's
    // accept then finds none.
    const int spare = taken.back();
    taken.pop_back();
    ::close(spare);
    RawClient waiting(config.socket.string());
    ASSERT_TRUE(waiting.connected());
    const double cpu_before = cpu_s();
    std::this_thread::sleep_for(1s);
    const double cpu_used = cpu_s() - cpu_before;
    for (const int fd : taken)
      ::close(fd);
    ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &saved), 0);
    // An accept loop that retried at once would burn the whole second on one core; backing off
    // every 200 ms costs microseconds. A tenth of a second is slack for the test's own threads.
    EXPECT_LT(cpu_used, 0.1);
    // Once descriptors are free the waiting connection is served.
    EXPECT_TRUE(waiting.request({{"call", "status"}}, 5s)["ok"]);
    io.stop();
    loop.join();
  }
  fs::remove_all(dir);
}

}  // namespace
