#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace bench::daemon {

/// Where a benchd listens: its Unix socket, or HOST:PORT over TCP (with the token it wants).
struct DaemonAddress {
  std::string socket;
  std::string tcp;  ///< "HOST:PORT"; when set, used instead of the socket
  std::string token;
};

/// A TCP address as `HOST:PORT` names it: the one reading of that form, for the clients' `--tcp`,
/// the web console's `--listen` and its daemons.
struct HostPort {
  std::string host;  ///< a name, an IPv4 address, or an IPv6 address without its brackets
  std::uint16_t port = 0;
};

/// Reads `HOST:PORT`; an IPv6 address is written in brackets (`[::1]:7001`, RFC 3986), since its
/// colons would be read as the port's. \throws std::invalid_argument saying what is not a host or
/// a port (0 to 65535).
HostPort parse_host_port(const std::string& text);

/// `HOST:PORT` again, an IPv6 address in brackets: what parse_host_port() reads back.
std::string host_port_text(const std::string& host, std::uint16_t port);

/// How long a call waits for its reply by default: benchd answers every call on its event loop
/// (a submission after its validation, bounded to a few seconds), so a minute means it is stuck.
inline constexpr std::chrono::milliseconds default_call_timeout{60000};

/// Sends one request to the daemon and returns its reply (any "ok"). \throws std::runtime_error
/// naming the address when it cannot connect, the connection ends before the reply, or no reply
/// came within `timeout` (a daemon that is stopped or hung).
nlohmann::json call_daemon(const DaemonAddress& to, nlohmann::json request,
                           std::chrono::milliseconds timeout = default_call_timeout);

/// The submit request of the campaign `file` (absolute): its path and the texts of every file it
/// reads, read here with the caller's own rights (procedures::read_campaign_files, docs/daemon.md
/// "submit"). \throws devices::InputError naming the file that cannot be read.
nlohmann::json submit_request(const std::filesystem::path& file);

/// "the Unix socket PATH" or "tcp HOST:PORT": how messages name a daemon.
std::string describe(const DaemonAddress& address);

}  // namespace bench::daemon
