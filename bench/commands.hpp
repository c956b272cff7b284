#pragma once

namespace CLI {  // NOLINT(readability-identifier-naming): CLI11's own namespace
class App;
}

/// The `bench` command line: one function per subcommand, each adding itself to the app.
namespace bench {

/// `bench sim-imu`: writes a recording from the simulated IMU.
void add_sim_imu_command(CLI::App& app);

/// `bench align`: aligns a recording offline.
void add_align_command(CLI::App& app);

/// `bench allan`: the Allan deviation and noise figures of a static recording, offline.
void add_allan_command(CLI::App& app);

/// `bench devsim`: runs the simulated devices of a bench config as servers.
void add_devsim_command(CLI::App& app);

/// `bench run`: runs a campaign in the foreground.
void add_run_command(CLI::App& app);

/// `bench coefficients export|import`: calibration coefficients between a store and a file.
void add_coefficients_command(CLI::App& app);

/// `bench report`: a campaign's report from its store, or a results CSV tabulated like one.
void add_report_command(CLI::App& app);

/// `bench realign`: a stored campaign re-aligned with other coefficients, side by side.
void add_realign_command(CLI::App& app);

/// `bench web`: the technician's web console over one or more daemons' control APIs.
void add_web_command(CLI::App& app);

/// `bench submit|list|status|pause|resume|abort|results`: a running benchd's control API.
void add_daemon_commands(CLI::App& app);

}  // namespace bench
