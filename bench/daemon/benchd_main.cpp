// `benchd`: the bench daemon. One Asio event loop serves the control API and the stop signals;
// the campaign worker runs the queue on its own thread (docs/daemon.md).
#include <csignal>
#include <exception>
#include <filesystem>
#include <iostream>

#include <CLI/CLI.hpp>
#include <asio/io_context.hpp>
#include <asio/signal_set.hpp>
#include <spdlog/spdlog.h>

#include "bench/daemon/api_server.hpp"
#include "bench/daemon/campaign_worker.hpp"
#include "bench/daemon/control_api.hpp"
#include "bench/daemon/daemon_config.hpp"
#include "bench/daemon/daemon_log.hpp"
#include "bench/version.hpp"
#include "devices/config/bench_config.hpp"
#include "devices/input_error.hpp"
#include "procedures/store.hpp"

namespace {

void serve(const std::filesystem::path& config_file) {
  // First, so that the config's max_connections is checked against the limit in force.
  const std::size_t descriptors = bench::daemon::raise_descriptor_limit();
  const bench::daemon::DaemonConfig config =
      bench::daemon::load_daemon_config(config_file, descriptors);
  const devices::config::BenchConfig bench = devices::config::load_bench_config(config.bench);
  std::filesystem::create_directories(config.data_dir);
  bench::daemon::start_logging(config.log);
  // Opened once here, so that a store this build cannot use, a read-only or a corrupt one stops
  // the daemon at once (not every submission later), and migrated before the threads open
  // their own connections.
  {
    procedures::Store store(config.data_dir / "bench.sqlite");
    store.check();
  }

  asio::io_context io;
  bench::daemon::CampaignWorker worker(config, bench);
  bench::daemon::ControlApi api(io, config, bench, worker);
  bench::daemon::ApiServer server(io, config, api);
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&io](const asio::error_code& ec, int signal) {
    if (ec) return;
    spdlog::info(
        "signal {}: stopping; a running campaign stops safely and resumes at the next "
        "start",
        signal);
    io.stop();
  });
  std::signal(SIGPIPE, SIG_IGN);  // a client gone mid-reply is an error code, not a death

  // What started, on standard output for scripts and tests (the log has it too).
  std::cout << "socket " << config.socket.string() << std::endl;
  if (config.tcp) std::cout << "tcp " << server.tcp_address() << std::endl;
  spdlog::info(
      "benchd {} on {} with bench {}, store {}, control API at {}{} (at most {} connections; "
      "{} descriptors)",
      bench::version_text(), config.file.string(), config.bench.string(),
      (config.data_dir / "bench.sqlite").string(), config.socket.string(),
      config.tcp ? " and tcp " + server.tcp_address() : std::string(), config.max_connections,
      descriptors);
  worker.start();
  io.run();
  spdlog::info("stopped");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "benchd: the turntable alignment bench's daemon. Runs submitted campaigns one at "
      "a time from a persistent queue, rides through device faults, resumes after a "
      "crash, and answers the control API (bench submit|list|status|pause|resume|abort|"
      "results)"};
  app.set_version_flag("--version", "benchd " + bench::version_text(),
                       "Print the version and the source commit, and exit");
  std::string config;
  app.add_option("--config", config, "The daemon's config (configs/benchd.yaml, docs/daemon.md)")
      ->required()
      ->check(CLI::ExistingFile);
  try {
    app.parse(argc, argv);
    serve(config);
  } catch (const CLI::Success& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "benchd: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const devices::InputError& e) {
    std::cerr << "benchd: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "benchd: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
