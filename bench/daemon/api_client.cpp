#include "bench/daemon/api_client.hpp"

#include <stdexcept>

#include <asio/connect.hpp>
#include <asio/io_context.hpp>
#include <asio/ip/tcp.hpp>
#include <asio/local/stream_protocol.hpp>
#include <asio/read_until.hpp>
#include <asio/streambuf.hpp>
#include <asio/write.hpp>

namespace bench::daemon {
namespace {

template <class Socket>
nlohmann::json exchange(Socket& socket, const std::string& line, const std::string& where) {
  asio::error_code ec;
  asio::write(socket, asio::buffer(line), ec);
  asio::streambuf reply;
  if (!ec) asio::read_until(socket, reply, '\n', ec);
  if (ec) throw std::runtime_error("benchd at " + where + ": " + ec.message());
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

nlohmann::json call_daemon(const DaemonAddress& to, nlohmann::json request) {
  asio::io_context io;
  if (!to.token.empty()) request["token"] = to.token;
  const std::string line = request.dump() + "\n";
  if (!to.tcp.empty()) {
    const auto colon = to.tcp.rfind(':');
    if (colon == std::string::npos) {
      throw std::invalid_argument("--tcp '" + to.tcp + "' is not HOST:PORT");
    }
    asio::ip::tcp::resolver resolver(io);
    asio::ip::tcp::socket socket(io);
    asio::error_code ec;
    asio::connect(socket, resolver.resolve(to.tcp.substr(0, colon), to.tcp.substr(colon + 1), ec),
                  ec);
    if (ec) throw std::runtime_error("no benchd at tcp " + to.tcp + ": " + ec.message());
    return exchange(socket, line, "tcp " + to.tcp);
  }
  asio::local::stream_protocol::socket socket(io);
  asio::error_code ec;
  socket.connect(asio::local::stream_protocol::endpoint(to.socket), ec);
  if (ec) {
    throw std::runtime_error("no benchd at " + to.socket + ": " + ec.message() +
                             " (is benchd running? --socket names its socket)");
  }
  return exchange(socket, line, to.socket);
}

}  // namespace bench::daemon
