#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "devices/config/yaml_node.hpp"
#include "procedures/runner.hpp"

/// The bench daemon `benchd`: its config, its services and its control API (docs/daemon.md).
namespace bench::daemon {

/// The optional TCP listener of the control API (benchd config `tcp`).
struct TcpConfig {
  std::string address = "127.0.0.1";
  std::uint16_t port = 0;  ///< 0: a free port (printed at start)
  std::string token;       ///< every request must carry it (required, loopback included)
};

/// The daemon's log (benchd config `log`): the console and a rotating file.
struct LogConfig {
  std::filesystem::path file;        ///< default DATA_DIR/benchd.log
  std::size_t max_bytes = 10 << 20;  ///< a file is rotated at this size
  std::size_t files = 5;             ///< rotated files kept
};

/// A benchd config (docs/daemon.md), paths resolved against the config file's folder.
struct DaemonConfig {
  std::filesystem::path file;
  std::filesystem::path bench;     ///< the bench config
  std::filesystem::path data_dir;  ///< bench.sqlite, recordings/, reports/
  std::filesystem::path socket;    ///< the Unix socket of the control API (mode 0660)
  std::optional<TcpConfig> tcp;
  LogConfig log;
  /// A bench served by `bench devsim --time-scale K` runs on a clock K times faster; 0: real time
  /// (hardware, or an in-process simulation, which has its own clock).
  double time_scale = 0.0;
  procedures::SuspendPolicy suspend;  ///< enabled
  std::string notify;                 ///< shell command run at every campaign's end; empty: none
  /// A longer request line is refused; it holds a submitted campaign's texts (at most
  /// procedures::max_campaign_bytes, a little longer as JSON).
  std::size_t max_request_bytes = std::size_t{4} << 20;
  /// Control API connections open at once, both listeners together; one more is refused. A lab
  /// has a few technicians and scripts; 256 leaves room for 200 clients at once (which benchd
  /// has always served) and 128 + 256 descriptors are far below the 1024 select() allows.
  std::size_t max_connections = 256;
  /// Of max_connections, the last ones kept for the Unix socket (the command line and the
  /// console, in the socket's group): TCP clients, token or not, take at most max_connections -
  /// reserved_connections, so that no TCP flood keeps `bench status` out (PostgreSQL's
  /// reserved connections). Default min(16, max_connections / 4).
  std::size_t reserved_connections = 16;
  /// Connections one peer holds at once: a Unix socket's peer is its user (SO_PEERCRED), a TCP
  /// peer its address. One client flooding benchd leaves the others their places. Default
  /// min(200, max_connections): what one client has always been served.
  std::size_t max_connections_per_peer = 200;
  /// A connection that sends nothing (or reads no reply) this long is closed [s].
  double idle_timeout_s = 60.0;
  /// A request line once started must end within this [s], or it is refused and closed.
  double line_timeout_s = 10.0;
};

/// Descriptors benchd keeps for everything but the control API's connections: its store
/// connections, log, listeners and event loops, and a campaign's device links, simulators,
/// recordings and report (at most 40 seen through a campaign on the in-process simulation:
/// three times that, for a bench with more links and a report being written).
inline constexpr std::size_t reserved_descriptors = 128;

/// Loads and validates a benchd config. \param descriptor_limit  the open-file limit benchd
/// runs with: max_connections and reserved_descriptors must fit in it. \throws
/// devices::InputError naming file:line:key, also for a TCP listener without a token.
DaemonConfig load_daemon_config(const std::filesystem::path& file, std::size_t descriptor_limit);

/// A token from a config (the TCP listener's, the web console's): 16 characters at least, none of
/// them blank or a control character. \throws devices::InputError naming the node otherwise.
std::string token_of(const devices::config::YamlNode& node);

/// Sets the soft limit of open descriptors (RLIMIT_NOFILE) to the hard one, but never above
/// FD_SETSIZE: libmodbus and the simulators wait with select(), which cannot watch a higher
/// descriptor (past it, opening one fails with EMFILE instead). \return the limit in force.
std::size_t raise_descriptor_limit();

}  // namespace bench::daemon
