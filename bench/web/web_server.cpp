#include "bench/web/web_server.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstring>
#include <fstream>
#include <regex>
#include <set>
#include <stdexcept>
#include <system_error>
#include <thread>

#include <civetweb.h>

#include "bench/daemon/control_api.hpp"
#include "devices/text.hpp"
#include "procedures/campaign.hpp"

namespace bench::web {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using std::chrono::milliseconds;

// A submission waits this long for the daemon's validation (bounded to seconds by the plan's
// limits, docs/daemon.md); the other calls are answered at once.
constexpr milliseconds control_timeout{30000};
// An event stream sends a comment this often when nothing changed, so that proxies and the
// browser keep it open and a closed page is noticed.
constexpr milliseconds keep_alive_period{15000};
// Worker threads beyond the event streams: every other request is served by these.
constexpr std::size_t spare_threads = 16;
// Accepted connections waiting for a worker; more wait in the kernel's listen backlog.
constexpr int connection_queue = 64;
// Connections one client address may hold open through the front (a browser opens six at most,
// and one more for each page's stream): the others' share stays free.
constexpr std::size_t connections_per_client = 24;
// The longest file of a report served (a report with its figures is a few MB).
constexpr std::uintmax_t max_report_file_bytes = std::uintmax_t{64} << 20;

// A refusal: its status and the sentence the page shows.
struct HttpError : std::runtime_error {
  HttpError(int code, const std::string& why) : std::runtime_error(why), status(code) {}
  int status;
};

const std::string token_cookie = "bench_token";

// Headers every response carries: nothing is framed, sniffed or sent to another site.
void security_headers(mg_connection* conn) {
  mg_response_header_add(conn, "X-Content-Type-Options", "nosniff", -1);
  mg_response_header_add(conn, "X-Frame-Options", "DENY", -1);
  mg_response_header_add(conn, "Referrer-Policy", "no-referrer", -1);
}

int send(mg_connection* conn, int status, const std::string& type, const std::string& body,
         const std::string& csp,
         const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  mg_response_header_start(conn, status);
  mg_response_header_add(conn, "Content-Type", type.c_str(), -1);
  mg_response_header_add(conn, "Content-Length", std::to_string(body.size()).c_str(), -1);
  mg_response_header_add(conn, "Cache-Control", "no-store", -1);
  mg_response_header_add(conn, "Content-Security-Policy", csp.c_str(), -1);
  security_headers(conn);
  for (const auto& [name, value] : extra)
    mg_response_header_add(conn, name.c_str(), value.c_str(), -1);
  mg_response_header_send(conn);
  if (!body.empty()) mg_write(conn, body.data(), body.size());
  return status;
}

// The console's own pages: scripts and styles from itself only.
const std::string page_csp =
    "default-src 'self'; img-src 'self' data:; style-src 'self'; script-src 'self'; "
    "connect-src 'self'; frame-ancestors 'none'; form-action 'self'";
// A report is the daemon's HTML with inline figures and styles, shown sandboxed: no script.
const std::string report_csp =
    "sandbox allow-popups; default-src 'none'; style-src 'unsafe-inline'; img-src 'self' data:";

int send_json(mg_connection* conn, int status, const json& body,
              const std::vector<std::pair<std::string, std::string>>& extra = {}) {
  return send(conn, status, "application/json; charset=utf-8",
              body.dump(-1, ' ', false, json::error_handler_t::replace), "default-src 'none'",
              extra);
}

std::string header(mg_connection* conn, const char* name) {
  const char* value = mg_get_header(conn, name);
  return value == nullptr ? "" : value;
}

// The value of `key` in a query string ("bench=0&campaign_id=3"), or empty.
std::string query_value(const std::string& query, const std::string& key) {
  std::vector<char> value(query.size() + 1);
  const int n = mg_get_var(query.c_str(), query.size(), key.c_str(), value.data(), value.size());
  return n < 0 ? "" : std::string(value.data(), static_cast<std::size_t>(n));
}

std::int64_t integer_of(const std::string& text, const std::string& what) {
  if (text.empty() || text.size() > 12 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    throw HttpError(400, what + " must be a whole number");
  }
  return std::stoll(text);
}

// A request body: at most `limit` bytes of UTF-8 JSON, an object without a repeated key, all of
// it within `timeout` of its start. civetweb's mg_read waits until it has every byte asked for,
// for as long as bytes trickle in; so the body is read a byte at a time (what came with the head
// is copied from civetweb's buffer), each read waiting at most request_timeout_s, and the
// deadline is checked between them: a body takes at most twice that.
json read_body(mg_connection* conn, std::size_t limit, double timeout_s) {
  const mg_request_info* info = mg_get_request_info(conn);
  if (info->content_length < 0) throw HttpError(411, "a request body needs its Content-Length");
  if (static_cast<std::uint64_t>(info->content_length) > limit) {
    throw HttpError(413, "the request body is longer than " + std::to_string(limit) + " bytes");
  }
  std::string body(static_cast<std::size_t>(info->content_length), '\0');
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(timeout_s));
  for (std::size_t got = 0; got < body.size(); ++got) {
    if (std::chrono::steady_clock::now() > deadline) {
      throw HttpError(408, "the request body did not arrive within " +
                               std::to_string(static_cast<int>(timeout_s)) + " s");
    }
    if (mg_read(conn, body.data() + got, 1) != 1) {
      throw HttpError(400, "the request body ended early");
    }
  }
  if (const auto fault = devices::find_text_fault(body)) {
    throw HttpError(400, "the request body holds " + fault->what + " at byte offset " +
                             std::to_string(fault->offset) + ": it must be UTF-8 JSON");
  }
  // Each open object's keys so far: a repeated key is refused (which value would count?).
  std::vector<std::set<std::string>> keys;
  std::string repeated;
  json parsed;
  try {
    parsed = json::parse(body, [&](int, json::parse_event_t event, json& value) {
      if (event == json::parse_event_t::object_start) keys.emplace_back();
      if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
      if (event == json::parse_event_t::key && !keys.empty() &&
          !keys.back().insert(value.get<std::string>()).second && repeated.empty()) {
        repeated = value.get<std::string>();
      }
      return true;
    });
  } catch (const json::parse_error& e) {
    throw HttpError(400, std::string("the request body is not JSON: ") + e.what());
  }
  if (!repeated.empty())
    throw HttpError(400, "the request body repeats the key '" + repeated + "'");
  if (!parsed.is_object()) throw HttpError(400, "the request body must be a JSON object");
  return parsed;
}

// The only keys a request takes.
void allow_only(const json& body, std::initializer_list<const char*> allowed) {
  for (const auto& item : body.items()) {
    const std::string& key = item.key();
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; })) {
      throw HttpError(400, "the request takes no key '" + key.substr(0, 40) + "'");
    }
  }
}

// The daemon's reply, or its refusal as an error the page shows (without the server's paths).
json daemon_reply(const BenchMonitor& monitor, const json& request) {
  json reply;
  try {
    reply = monitor.call(request, control_timeout);
  } catch (const std::exception& e) {
    throw HttpError(502,
                    "bench " + monitor.link().name + " unreachable: " + without_paths(e.what()));
  }
  if (!reply.value("ok", false)) {
    throw HttpError(
        400, "benchd refused: " + without_paths(reply.value("error", std::string("no reason"))));
  }
  return reply;
}

// A daemon's reply as the pages see it: its texts without the server's paths.
json viewable(json reply) {
  without_paths(reply);
  return reply;
}

// The campaign files the queue page offers: regular YAML files directly in the folder.
std::vector<std::string> campaign_files(const fs::path& folder) {
  std::vector<std::string> names;
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const std::string ext = it->path().extension().string();
    if ((ext == ".yaml" || ext == ".yml") && name.front() != '.' && it->is_regular_file(ec) &&
        !devices::find_text_fault(name)) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// A campaign named by the page: one of the folder's files, read with the console's rights, as
// `bench submit` reads one (docs/daemon.md "submit").
json submission(const BenchMonitor& monitor, const json& body) {
  const auto file = body.find("file");
  if (file == body.end() || !file->is_string()) throw HttpError(400, "no campaign \"file\"");
  const std::string name = file->get<std::string>();
  const std::vector<std::string> offered = campaign_files(monitor.link().campaigns);
  if (std::find(offered.begin(), offered.end(), name) == offered.end()) {
    throw HttpError(404, "no campaign file '" + devices::valid_utf8(name.substr(0, 80)) + "' in " +
                             monitor.link().campaigns.string());
  }
  try {
    return daemon::submit_request(fs::absolute(monitor.link().campaigns / name));
  } catch (const std::exception& e) {
    throw HttpError(400, e.what());
  }
}

std::string content_type(const fs::path& file) {
  const std::string ext = file.extension().string();
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".json") return "application/json; charset=utf-8";
  if (ext == ".csv") return "text/csv; charset=utf-8";
  if (ext == ".md" || ext == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

// civetweb's workers run on 100 KiB stacks (Debian's build), too little for a YAML campaign's
// parse or a JSON reply's dump under the sanitizers, and little enough to be a risk anywhere: each
// request is served on a thread with the system's stack while the worker waits for it. The worker
// touches the connection no more meanwhile.
extern "C" int dispatch(mg_connection* conn, void* server) {
  int status = 500;
  try {
    std::thread served([&] { status = static_cast<WebServer*>(server)->serve(conn); });
    served.join();
  } catch (const std::system_error&) {
    // No thread to be had: the host is out of them, and says so in one line.
    mg_send_http_error(conn, 503, "bench web has no thread for the request; try again later");
    return 503;
  }
  // After a handler, civetweb reads and drops what is left of the request's body before it
  // closes the connection, for as long as a client trickles it in. mg_send_http_error marks the
  // connection to be closed at once instead; with the reply already sent it sends nothing more
  // (its status 204 has no body).
  mg_send_http_error(conn, 204, "%s", "");
  return status;
}

extern "C" int log_message(const mg_connection*, const char* message) {
  // civetweb's own errors (a failed TLS handshake, a bad request line): one line each.
  std::fprintf(stderr, "bench web: %s\n", message);
  return 1;
}

}  // namespace

WebServer::WebServer(const WebConfig& config, std::map<std::string, Asset> assets)
    : config_(config), assets_(std::move(assets)) {
  check_web_config(config_);
  for (const BenchLink& link : config_.benches)
    monitors_.push_back(std::make_unique<BenchMonitor>(link, config_));
  // With TLS, or on IPv6 (Debian's civetweb is built without it), the HTTP server listens on a
  // loopback port of its own behind the front.
  const bool fronted =
      !config_.certificate.empty() || config_.listen_host.find(':') != std::string::npos;
  mg_init_library(0);
  const std::string host =
      fronted || config_.listen_host == "localhost" ? "127.0.0.1" : config_.listen_host;
  const std::string ports = host + ":" + (fronted ? "0" : std::to_string(config_.listen_port));
  const std::string threads = std::to_string(config_.max_streams + spare_threads);
  const std::string timeout = std::to_string(static_cast<long>(config_.request_timeout_s * 1000.0));
  const std::string queue = std::to_string(connection_queue);
  std::vector<const char*> options = {"listening_ports",
                                      ports.c_str(),
                                      "num_threads",
                                      threads.c_str(),
                                      "request_timeout_ms",
                                      timeout.c_str(),
                                      "enable_keep_alive",
                                      "no",
                                      "connection_queue",
                                      queue.c_str(),
                                      "max_request_size",
                                      "16384",
                                      "enable_directory_listing",
                                      "no",
                                      "decode_url",
                                      "no"};  // decoded here, NUL-checked
  // No CORS: by default civetweb answers every preflight itself, granting any origin ("*") any
  // method and header; with these empty it answers none, and serve() refuses them.
  for (const char* cors : {"access_control_allow_origin", "access_control_allow_methods",
                           "access_control_allow_headers"}) {
    options.insert(options.end(), {cors, ""});
  }
  options.push_back(nullptr);
  mg_callbacks callbacks{};
  callbacks.log_message = log_message;
  mg_init_data init{&callbacks, this, options.data()};
  char error[256] = "";
  unsigned code = 0;
  mg_error_data error_data{&code, error, sizeof error};
  context_ = mg_start2(&init, &error_data);
  if (context_ == nullptr) {
    monitors_.clear();
    throw std::runtime_error("bench web cannot listen on " + ports + ": " + error);
  }
  mg_set_request_handler(context_, "/", dispatch, this);
  mg_server_port bound[4]{};
  if (mg_get_server_ports(context_, 4, bound) > 0) port_ = bound[0].port;
  if (fronted) {
    try {
      front_ = std::make_unique<Front>(
          config_.listen_host, config_.listen_port, config_.certificate,
          static_cast<unsigned short>(port_),
          Front::Limits{config_.max_streams + spare_threads + connection_queue,
                        connections_per_client, config_.request_timeout_s, 60.0});
    } catch (...) {
      shut_down();
      throw;
    }
    port_ = front_->port();
  }
}

WebServer::~WebServer() {
  shut_down();
}

void WebServer::shut_down() {
  stopping_ = true;
  front_.reset();
  // The streams wait on their monitors: stopped first, they let mg_stop join every thread, and
  // only then are they destroyed.
  for (const auto& m : monitors_)
    m->stop();
  mg_stop(context_);
  monitors_.clear();
}

std::string WebServer::url() const {
  return (config_.certificate.empty() ? "http://" : "https://") +
         daemon::host_port_text(config_.listen_host, static_cast<std::uint16_t>(port_)) + "/";
}

WebServer::Role WebServer::role_of(mg_connection* conn) const {
  std::string token;
  const std::string authorization = header(conn, "Authorization");
  if (authorization.rfind("Bearer ", 0) == 0) {
    token = authorization.substr(7);
  } else {
    const std::string cookies = header(conn, "Cookie");
    std::vector<char> value(cookies.size() + 1);
    const int n = mg_get_cookie(cookies.c_str(), token_cookie.c_str(), value.data(), value.size());
    if (n > 0) token.assign(value.data(), static_cast<std::size_t>(n));
  }
  if (daemon::same_token(token, config_.operator_token)) return Role::operator_;
  if (daemon::same_token(token, config_.viewer_token)) return Role::viewer;
  return Role::none;
}

void WebServer::check_origin(mg_connection* conn) const {
  // A browser names where a request comes from: Sec-Fetch-Site (secure contexts, loopback
  // included) and Origin (every POST, and every cross-origin request). A script that is not in a
  // browser sends neither, and needs its token like everyone.
  const std::string site = header(conn, "Sec-Fetch-Site");
  if (!site.empty() && site != "same-origin") {
    throw HttpError(403, "bench web answers its own pages only (Sec-Fetch-Site: " +
                             devices::valid_utf8(site.substr(0, 40)) + ")");
  }
  const std::string origin = header(conn, "Origin");
  if (origin.empty()) return;
  const std::string own =
      (config_.certificate.empty() ? "http://" : "https://") + header(conn, "Host");
  const bool same = origin.size() == own.size() &&
                    std::equal(origin.begin(), origin.end(), own.begin(), [](char a, char b) {
                      return std::tolower(static_cast<unsigned char>(a)) ==
                             std::tolower(static_cast<unsigned char>(b));
                    });
  if (!same) {
    throw HttpError(403, "bench web answers its own pages only, not a page of " +
                             devices::valid_utf8(origin.substr(0, 80)));
  }
}

BenchMonitor& WebServer::bench_of(const std::string& query) const {
  const std::string text = query_value(query, "bench");
  const std::int64_t index = text.empty() ? 0 : integer_of(text, "bench");
  if (index >= static_cast<std::int64_t>(monitors_.size())) {
    throw HttpError(404,
                    "no bench " + text + " (there are " + std::to_string(monitors_.size()) + ")");
  }
  return *monitors_[static_cast<std::size_t>(index)];
}

int WebServer::serve(mg_connection* conn) {
  const mg_request_info* info = mg_get_request_info(conn);
  const std::string method = info->request_method;
  const std::string raw = info->local_uri != nullptr ? info->local_uri : "/";
  try {
    if (stopping_) throw HttpError(503, "bench web is stopping");
    // Decoded here rather than by civetweb, whose C string would end at an encoded NUL.
    std::string path(raw.size() + 1, '\0');
    const int decoded = mg_url_decode(raw.c_str(), static_cast<int>(raw.size()), path.data(),
                                      static_cast<int>(path.size()), 0);
    if (decoded < 0) throw HttpError(400, "the path is not URL-encoded text");
    path.resize(static_cast<std::size_t>(decoded));
    if (devices::find_text_fault(path)) {
      throw HttpError(400, "the path is not UTF-8 or holds a NUL byte");
    }
    // A preflight asks whether a page of another origin may send what a form cannot: never.
    if (method == "OPTIONS") {
      throw HttpError(403, "bench web grants no cross-origin request (no CORS)");
    }
    if (path.rfind("/api/", 0) == 0) {
      check_origin(conn);
      return serve_api(conn, method, path, role_of(conn));
    }
    if (method != "GET" && method != "HEAD") throw HttpError(405, "only GET serves files");
    if (path.rfind("/reports/", 0) == 0) {
      if (role_of(conn) == Role::none) throw HttpError(401, "the report needs a token");
      return serve_report(conn, path);
    }
    // The page and its scripts: from memory, by exact path; nothing else is a file here.
    const auto asset = assets_.find(path == "/index.html" ? "/" : path);
    if (asset == assets_.end()) throw HttpError(404, "no such page");
    return send(conn, 200, asset->second.type, asset->second.body, page_csp);
  } catch (const HttpError& e) {
    return send_json(conn, e.status, {{"ok", false}, {"error", e.what()}});
  } catch (const std::exception& e) {
    return send_json(conn, 500, {{"ok", false}, {"error", e.what()}});
  }
}

int WebServer::serve_api(mg_connection* conn, const std::string& method, const std::string& path,
                         Role role) {
  const mg_request_info* info = mg_get_request_info(conn);
  const std::string query = info->query_string != nullptr ? info->query_string : "";
  const std::string call = path.substr(5);
  if (method == "POST") {
    // A control request carries a header that no cross-site form can send, and JSON, which a
    // form cannot either without the preflight this server never grants: no CSRF.
    if (header(conn, "X-Bench-Console").empty()) {
      throw HttpError(403,
                      "a control request needs the X-Bench-Console header (send it from "
                      "the console's page or a script)");
    }
    if (header(conn, "Content-Type").rfind("application/json", 0) != 0) {
      throw HttpError(415, "a control request's body must be application/json");
    }
    if (call == "login") {
      // The one body read before its sender is known: small, and within its deadline.
      const json body = read_body(conn, config_.max_body_bytes, config_.request_timeout_s);
      allow_only(body, {"token"});
      const auto token = body.find("token");
      const std::string t =
          token != body.end() && token->is_string() ? token->get<std::string>() : "";
      const bool op = daemon::same_token(t, config_.operator_token);
      if (!op && !daemon::same_token(t, config_.viewer_token)) {
        throw HttpError(401, "that is neither the viewer's nor the operator's token");
      }
      const std::string cookie = token_cookie + "=" + t + "; Path=/; HttpOnly; SameSite=Strict" +
                                 (config_.certificate.empty() ? "" : "; Secure");
      return send_json(conn, 200, {{"ok", true}, {"role", op ? "operator" : "viewer"}},
                       {{"Set-Cookie", cookie}});
    }
    if (call == "logout") {
      return send_json(
          conn, 200, {{"ok", true}},
          {{"Set-Cookie", token_cookie + "=; Path=/; Max-Age=0; HttpOnly; SameSite=Strict"}});
    }
    // Decided before the body is read: a client without the operator's token sends nothing
    // that is read.
    if (role == Role::none) throw HttpError(401, "this needs the operator's token");
    if (role != Role::operator_) throw HttpError(403, "a viewer cannot control the bench");
    const json body = read_body(conn, config_.max_body_bytes, config_.request_timeout_s);
    BenchMonitor& monitor = bench_of(query);
    json reply;
    if (call == "pause" || call == "resume" || call == "abort") {
      allow_only(body, {});
      reply = daemon_reply(monitor, {{"call", call}});
    } else if (call == "cancel") {
      allow_only(body, {"queue_id"});
      const auto id = body.find("queue_id");
      if (id == body.end() || !id->is_number_integer()) throw HttpError(400, "no \"queue_id\"");
      reply = daemon_reply(monitor, {{"call", "cancel"}, {"queue_id", *id}});
    } else if (call == "plan" || call == "submit") {
      allow_only(body, {"file"});
      json request = submission(monitor, body);
      if (call == "plan") request["dry_run"] = true;
      reply = daemon_reply(monitor, request);
    } else {
      throw HttpError(404, "no control call '" + devices::valid_utf8(call.substr(0, 40)) + "'");
    }
    return send_json(conn, 200, viewable(reply));
  }
  if (method != "GET") throw HttpError(405, "the API takes GET and POST");
  if (call == "session") {
    json benches = json::array();
    for (const auto& m : monitors_)
      benches.push_back(m->link().name);
    return send_json(
        conn, 200,
        {{"ok", true},
         {"role", role == Role::operator_ ? "operator"
                  : role == Role::viewer  ? "viewer"
                                          : "none"},
         {"insecure_http", config_.certificate.empty() && !is_loopback(config_.listen_host)},
         {"benches", benches}});
  }
  if (role == Role::none) throw HttpError(401, "this needs the viewer's or the operator's token");
  BenchMonitor& monitor = bench_of(query);
  if (call == "events") return serve_events(conn, monitor);
  if (call == "state") {
    BenchMonitor::Cursor cursor;
    return send_json(conn, 200, monitor.update(cursor));
  }
  if (call == "campaigns") {
    return send_json(conn, 200,
                     {{"ok", true},
                      {"folder", monitor.link().campaigns.string()},
                      {"files", campaign_files(monitor.link().campaigns)}});
  }
  if (call == "results") {
    const std::int64_t id = integer_of(query_value(query, "campaign_id"), "campaign_id");
    json results = viewable(daemon_reply(monitor, {{"call", "results"}, {"campaign_id", id}}));
    // Where the page opens the report, rather than where benchd keeps it.
    if (results["report"].is_string()) {
      const std::string bench = query_value(query, "bench");
      results["report"] = "/reports/" +
                          std::to_string(bench.empty() ? 0 : integer_of(bench, "bench")) + "/" +
                          std::to_string(id) + "/";
    }
    return send_json(conn, 200, results);
  }
  throw HttpError(404, "no API call '" + devices::valid_utf8(call.substr(0, 40)) + "'");
}

int WebServer::serve_events(mg_connection* conn, BenchMonitor& monitor) {
  // Counted before it is served: one stream over the cap is refused and holds nothing.
  if (streams_.fetch_add(1) >= config_.max_streams) {
    streams_.fetch_sub(1);
    throw HttpError(503, "bench web serves at most " + std::to_string(config_.max_streams) +
                             " open pages at once (max_streams); try again later");
  }
  struct Release {
    std::atomic<std::size_t>& n;
    ~Release() { n.fetch_sub(1); }
  } release{streams_};
  mg_response_header_start(conn, 200);
  mg_response_header_add(conn, "Content-Type", "text/event-stream; charset=utf-8", -1);
  mg_response_header_add(conn, "Cache-Control", "no-store", -1);
  security_headers(conn);
  mg_response_header_send(conn);
  BenchMonitor::Cursor cursor;
  // A write that cannot go on within request_timeout_s (a page that stopped reading) fails, and
  // ends the stream: a slow page costs its own thread only.
  const auto write = [conn](const std::string& text) {
    return mg_write(conn, text.data(), text.size()) == static_cast<int>(text.size());
  };
  while (!stopping_) {
    const std::uint64_t seen = monitor.version();
    const json update = monitor.update(cursor);
    if (!write("event: update\ndata: " +
               update.dump(-1, ' ', false, json::error_handler_t::replace) + "\n\n")) {
      break;
    }
    if (!monitor.wait_for(seen, keep_alive_period) && !stopping_ && !write(": alive\n\n")) break;
  }
  return 200;
}

int WebServer::serve_report(mg_connection* conn, const std::string& path) {
  // /reports/BENCH/CAMPAIGN/[FILE]: a file of the folder the daemon wrote the report to.
  static const std::regex pattern(
      R"(/reports/([0-9]{1,4})/([0-9]{1,12})/((?:[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99}/)?[A-Za-z0-9_-][A-Za-z0-9_.-]{0,99})?)");
  std::smatch m;
  if (!std::regex_match(path, m, pattern)) throw HttpError(404, "no such report file");
  BenchMonitor& monitor = bench_of("bench=" + m[1].str());
  const json results =
      daemon_reply(monitor, {{"call", "results"}, {"campaign_id", std::stoll(m[2].str())}});
  if (!results["report"].is_string())
    throw HttpError(404, "campaign " + m[2].str() + " has no report yet");
  const fs::path folder = fs::path(results["report"].get<std::string>()).parent_path();
  const fs::path file = folder / (m[3].matched ? m[3].str() : "report.html");
  // The pattern allows no "..": a symbolic link in the folder is the only way out, and the
  // canonical path must still be inside the folder.
  std::error_code ec;
  const fs::path real = fs::canonical(file, ec);
  const fs::path real_folder = fs::canonical(folder, ec);
  if (ec || real.native().rfind(real_folder.native() + "/", 0) != 0 || !fs::is_regular_file(real) ||
      fs::file_size(real, ec) > max_report_file_bytes) {
    throw HttpError(404, "no such file in the report of campaign " + m[2].str());
  }
  std::ifstream in(real, std::ios::binary);
  std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in && !in.eof()) throw HttpError(404, "the report file could not be read");
  return send(conn, 200, content_type(real), body, report_csp);
}

}  // namespace bench::web
