// `bench`: the command-line tool of the turntable alignment bench.
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>

#include "bench/commands.hpp"
#include "bench/version.hpp"
#include "devices/input_error.hpp"
#include "procedures/runner.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Turntable alignment bench: simulate, align and report SINS initial alignment"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "bench " + bench::version_text(),
                       "Print the version and the source commit, and exit");
  bench::add_sim_imu_command(app);
  bench::add_align_command(app);
  bench::add_allan_command(app);
  bench::add_devsim_command(app);
  bench::add_run_command(app);
  bench::add_coefficients_command(app);
  bench::add_report_command(app);
  bench::add_realign_command(app);
  bench::add_daemon_commands(app);
  bench::add_web_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error: CLI11's own message names the option and the value.
    std::cerr << "bench: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const procedures::Interrupted& e) {
    std::cerr << "bench: " << e.what() << '\n';
    return 130;
  } catch (const devices::InputError& e) {
    std::cerr << "bench: " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "bench: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
