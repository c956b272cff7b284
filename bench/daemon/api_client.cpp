#include "bench/daemon/api_client.hpp"

#include <optional>
#include <stdexcept>

#include <asio/connect.hpp>
#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/local/stream_protocol.hpp>
#include <asio/read_until.hpp>
#include <asio/streambuf.hpp>
#include <asio/write.hpp>

#include "procedures/campaign.hpp"

namespace bench::daemon {
namespace {

// Writes the request line and reads the reply line, all within `timeout` of the io_context's
// run: a daemon that accepted the connection but never answers (stopped, hung) is given up on.
template <class Socket>
nlohmann::json exchange(asio::io_context& io, Socket& socket, const std::string& line,
                        const std::string& where, std::chrono::milliseconds timeout) {
  asio::streambuf reply;
  std::optional<asio::error_code> result;
  asio::async_write(socket, asio::buffer(line), [&](const asio::error_code& ec, std::size_t) {
    if (ec) {
      result = ec;
      return;
    }
    asio::async_read_until(socket, reply, '\n',
                           [&](const asio::error_code& read, std::size_t) { result = read; });
  });
  io.run_for(timeout);
  if (!result) {
    throw std::runtime_error("benchd at " + where + " did not answer within " +
                             std::to_string(timeout.count()) + " ms");
  }
  if (*result) throw std::runtime_error("benchd at " + where + ": " + result->message());
  std::istream in(&reply);
  std::string text;
  std::getline(in, text);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error("benchd at " + where + " replied something that is not JSON");
  }
}

}  // namespace

HostPort parse_host_port(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    throw std::invalid_argument("'" + text + "' is not HOST:PORT");
  }
  HostPort a;
  a.host = text.substr(0, colon);
  if (a.host.front() == '[') {
    if (a.host.size() < 3 || a.host.back() != ']') {
      throw std::invalid_argument("'" + a.host + "' is not an IPv6 address in brackets");
    }
    a.host = a.host.substr(1, a.host.size() - 2);
  } else if (a.host.find(':') != std::string::npos) {
    throw std::invalid_argument("'" + text + "': an IPv6 address is written in brackets, [" +
                                a.host + "]:PORT");
  }
  const std::string port = text.substr(colon + 1);
  if (port.empty() || port.size() > 5 ||
      port.find_first_not_of("0123456789") != std::string::npos || std::stoi(port) > 65535) {
    throw std::invalid_argument("'" + port + "' is not a port (0 to 65535)");
  }
  a.port = static_cast<std::uint16_t>(std::stoi(port));
  return a;
}

std::string host_port_text(const std::string& host, std::uint16_t port) {
  return (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" +
         std::to_string(port);
}

nlohmann::json submit_request(const std::filesystem::path& file) {
  nlohmann::json files = nlohmann::json::object();
  for (const auto& [path, text] : procedures::read_campaign_files(file))
    files[path] = text;
  return {{"call", "submit"}, {"file", file.string()}, {"files", files}};
}

std::string describe(const DaemonAddress& address) {
  return address.tcp.empty() ? address.socket : "tcp " + address.tcp;
}

nlohmann::json call_daemon(const DaemonAddress& to, nlohmann::json request,
                           std::chrono::milliseconds timeout) {
  asio::io_context io;
  if (!to.token.empty()) request["token"] = to.token;
  const std::string line = request.dump() + "\n";
  if (!to.tcp.empty()) {
    HostPort where;
    try {
      where = parse_host_port(to.tcp);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--tcp ") + e.what());
    }
    asio::ip::tcp::resolver resolver(io);
    asio::ip::tcp::socket socket(io);
    asio::error_code ec;
    asio::connect(socket, resolver.resolve(where.host, std::to_string(where.port), ec), ec);
    if (ec) throw std::runtime_error("no benchd at tcp " + to.tcp + ": " + ec.message());
    return exchange(io, socket, line, describe(to), timeout);
  }
  asio::local::stream_protocol::socket socket(io);
  asio::error_code ec;
  socket.connect(asio::local::stream_protocol::endpoint(to.socket), ec);
  if (ec) {
    throw std::runtime_error("no benchd at " + to.socket + ": " + ec.message() +
                             " (is benchd running? --socket names its socket)");
  }
  return exchange(io, socket, line, describe(to), timeout);
}

}  // namespace bench::daemon
