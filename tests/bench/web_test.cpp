// bench web against a real benchd (the in-process simulation, idle unless a test runs a
// campaign): who may do what, what a hostile or careless client gets, and a daemon that stops
// answering. The browser test (web_console_browser.py) drives the pages themselves.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "tests/bench/daemon_fixture.hpp"
#include "tests/process.hpp"
#include "tests/text.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using daemon_test::source_dir;
using nlohmann::json;
using testing::HasSubstr;

const std::string viewer_token = "viewer-token-0123456789";
const std::string operator_token = "operator-token-0123456789";

struct HttpReply {
  int status = 0;  ///< 0: no reply within the timeout
  std::string head;
  std::string body;
  json json_body() const { return json::parse(body, nullptr, false); }
};

// A TCP connection to 127.0.0.1:port, every wait bounded.
class Connection {
 public:
  explicit Connection(int port) : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0)) {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  }
  ~Connection() { ::close(fd_); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  bool connected() const { return connected_; }
  bool send(const std::string& bytes) const {
    return ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL) ==
           static_cast<ssize_t>(bytes.size());
  }
  // What arrives until `until` has (empty: until the server closes, keep-alive being off) or
  // `timeout` passes; `closed` says whether the server closed.
  std::string receive(std::chrono::milliseconds timeout, const std::string& until = "",
                      bool* closed = nullptr) const {
    std::string in;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (until.empty() || in.find(until) == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd p{fd_, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) break;
      char chunk[8192];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) {
        if (closed != nullptr) *closed = true;
        break;
      }
      in.append(chunk, static_cast<std::size_t>(n));
    }
    return in;
  }

 private:
  int fd_;
  bool connected_ = false;
};

HttpReply parse_reply(const std::string& raw) {
  HttpReply r;
  const auto end = raw.find("\r\n\r\n");
  if (raw.rfind("HTTP/1.1 ", 0) != 0 || end == std::string::npos) return r;
  r.status = std::stoi(raw.substr(9, 3));
  r.head = raw.substr(0, end);
  r.body = raw.substr(end + 4);
  return r;
}

HttpReply http_exchange(int port, const std::string& request) {
  Connection c(port);
  if (!c.connected() || !c.send(request)) return {};
  return parse_reply(c.receive(10s));
}

HttpReply get(int port, const std::string& path, const std::string& headers = "") {
  return http_exchange(port, "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + headers + "\r\n");
}

// A control request as the console's page sends it, with `headers` instead when given.
HttpReply post(
    int port, const std::string& path, const std::string& body,
    const std::string& headers = "X-Bench-Console: 1\r\nContent-Type: application/json\r\n") {
  return http_exchange(port, "POST " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + headers +
                                 "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" +
                                 body);
}

std::string bearer(const std::string& token) {
  return "Authorization: Bearer " + token + "\r\n";
}

// The headers of the console page's own control request.
const std::string console_headers = "X-Bench-Console: 1\r\nContent-Type: application/json\r\n";

// The value of `key` in a tokens' file ("key: value" lines).
std::string token_in(const std::string& text, const std::string& key) {
  const auto at = text.find("\n" + key + ": ");
  if (at == std::string::npos) return "";
  const auto start = at + key.size() + 3;
  return text.substr(start, text.find('\n', start) - start);
}

class WebConsole : public daemon_test::BenchdFixture {
 protected:
  // benchd on the in-process simulation, idle.
  void start_daemon() { start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml"), true); }

  // bench web on a free loopback port over that daemon; `config` is the text of its --config.
  // Without tokens in it, they are kept in token_file() (made at the first start) and read here.
  void start_web(const std::string& config = "", std::vector<std::string> extra = {}) {
    std::vector<std::string> args{
        BENCH_EXECUTABLE, "web",           "--listen",    "127.0.0.1:0",
        "--daemon",       address_.socket, "--campaigns", source_dir + "/configs/campaigns"};
    if (!config.empty()) {
      test_text::write_text(dir_ / "web.yaml", config);
      args.insert(args.end(), {"--config", (dir_ / "web.yaml").string()});
    }
    const bool generated = config.find("viewer_token") == std::string::npos;
    if (generated) args.insert(args.end(), {"--token-file", token_file().string()});
    args.insert(args.end(), extra.begin(), extra.end());
    web_ = std::make_unique<test_process::Child>(args);
    const std::optional<std::string> line = web_->read_line(20s);
    ASSERT_TRUE(line) << "bench web printed no address";
    ASSERT_THAT(*line, testing::StartsWith("web "));
    url_ = line->substr(4);
    port_ = std::stoi(url_.substr(url_.rfind(':') + 1));
    if (generated) {
      const std::optional<std::string> tokens = web_->read_line(5s);
      ASSERT_TRUE(tokens) << "bench web named no tokens' file";
      tokens_line_ = *tokens;
      const std::string text = "\n" + test_text::read_text(token_file());
      viewer_ = token_in(text, "viewer_token");
      operator_ = token_in(text, "operator_token");
    } else {
      viewer_ = viewer_token;
      operator_ = operator_token;
    }
  }

  fs::path token_file() const { return dir_ / "web-tokens.yaml"; }

  // A self-signed certificate for 127.0.0.1: DIR/web.pem holds the key and the certificate, as
  // --certificate takes them, DIR/cert.pem the certificate alone, for a client to trust.
  fs::path make_certificate() const {
    const fs::path pem = dir_ / "web.pem";
    const test_process::RunResult made =
        test_process::run({"/usr/bin/openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes",
                           "-subj", "/CN=127.0.0.1", "-days", "1", "-keyout", pem.string(), "-out",
                           (dir_ / "cert.pem").string()});
    EXPECT_EQ(made.exit_code, 0) << made.err;
    test_text::write_text(pem, test_text::read_text(pem) + test_text::read_text(dir_ / "cert.pem"));
    return pem;
  }

  // A request with the operator's token, as a script sends it.
  HttpReply op_get(const std::string& path) const { return get(port_, path, bearer(operator_)); }
  HttpReply op_post(const std::string& path, const std::string& body) const {
    return post(port_, path, body, bearer(operator_) + console_headers);
  }

  void TearDown() override {
    web_.reset();
    BenchdFixture::TearDown();
  }

  static std::string token_config() {
    return "viewer_token: " + viewer_token + "\noperator_token: " + operator_token + "\n";
  }

  std::unique_ptr<test_process::Child> web_;
  std::string url_;
  int port_ = 0;
  std::string tokens_line_;  ///< what bench web said of its tokens' file
  std::string viewer_, operator_;
};

TEST_F(WebConsole, RefusesToListenOffLoopbackWithoutEncryptionOrWithBadTokens) {
  test_text::write_text(dir_ / "tokens.yaml", token_config());
  const test_process::RunResult clear =
      test_process::run({BENCH_EXECUTABLE, "web", "--listen", "0.0.0.0:0", "--daemon",
                         "/nonexistent.sock", "--config", (dir_ / "tokens.yaml").string()});
  EXPECT_EQ(clear.exit_code, 2);
  EXPECT_THAT(clear.err, HasSubstr("tls.certificate"));
  EXPECT_THAT(clear.err, HasSubstr("--insecure-http"));
  test_text::write_text(dir_ / "short.yaml",
                        "viewer_token: short\noperator_token: " + operator_token + "\n");
  const test_process::RunResult weak =
      test_process::run({BENCH_EXECUTABLE, "web", "--config", (dir_ / "short.yaml").string()});
  EXPECT_EQ(weak.exit_code, 2);
  EXPECT_THAT(weak.err, HasSubstr("short.yaml:1:viewer_token"));
  // A token is its session's cookie: one that a cookie cannot carry whole is refused, and its
  // length counts characters (eight of two bytes each are eight, not sixteen).
  for (const std::string bad :
       {"viewer-token;0123456789", "viewer-token,0123456789", "viewer-token\\0123456789",
        "viewer-t\u00f6ken-0123456789", "\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9\u00e9"}) {
    test_text::write_text(dir_ / "bad.yaml",
                          "viewer_token: '" + bad + "'\noperator_token: " + operator_token + "\n");
    const test_process::RunResult r =
        test_process::run({BENCH_EXECUTABLE, "web", "--daemon", "/nonexistent.sock", "--config",
                           (dir_ / "bad.yaml").string()});
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_THAT(r.err, HasSubstr("bad.yaml:1:viewer_token")) << bad;
  }
  const test_process::RunResult eight =
      test_process::run({BENCH_EXECUTABLE, "web", "--daemon", "/nonexistent.sock", "--config",
                         (dir_ / "bad.yaml").string()});
  EXPECT_THAT(eight.err, HasSubstr("this one has 8,"));
}

TEST_F(WebConsole, RefusesNoBenchesAndCountsANamesCharacters) {
  const std::string campaigns = source_dir + "/configs/campaigns";
  test_text::write_text(dir_ / "none.yaml", "benches: []\n");
  const test_process::RunResult none =
      test_process::run({BENCH_EXECUTABLE, "web", "--config", (dir_ / "none.yaml").string()});
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_THAT(none.err, HasSubstr("none.yaml:1:benches"));
  EXPECT_THAT(none.err, HasSubstr("no bench"));
  // 41 characters are too many, however few bytes; 40 of two bytes each (80 bytes) are fine.
  std::string long_name;
  for (int i = 0; i < 41; ++i)
    long_name += "\u00e9";
  test_text::write_text(dir_ / "long.yaml",
                        "benches:\n  - {name: " + long_name +
                            ", daemon: /nonexistent.sock, campaigns: " + campaigns + "}\n");
  const test_process::RunResult too_long =
      test_process::run({BENCH_EXECUTABLE, "web", "--config", (dir_ / "long.yaml").string()});
  EXPECT_EQ(too_long.exit_code, 2);
  EXPECT_THAT(too_long.err, HasSubstr("long.yaml:2:benches[0].name"));
  EXPECT_THAT(too_long.err, HasSubstr("41 characters"));
  const test_process::RunResult cli_long =
      test_process::run({BENCH_EXECUTABLE, "web", "--daemon", long_name + "=/nonexistent.sock"});
  EXPECT_EQ(cli_long.exit_code, 2);
  EXPECT_THAT(cli_long.err, HasSubstr("41 characters"));
  start_daemon();
  long_name.resize(long_name.size() - 2);
  start_web("benches:\n  - {name: " + long_name + ", daemon: " + address_.socket +
            ", campaigns: " + campaigns + "}\n");
  EXPECT_THAT(get(port_, "/api/session").json_body()["benches"], testing::Contains(long_name));
}

TEST_F(WebConsole, TokensAreMadeOnceReadableByTheSocketsGroupAndAlwaysNeeded) {
  start_daemon();
  start_web();
  // The first start makes the tokens' file, owner read-write and the daemon socket's group read.
  EXPECT_EQ(tokens_line_, "tokens: new ones in " + token_file().string());
  struct stat file {};
  struct stat socket {};
  ASSERT_EQ(::stat(token_file().c_str(), &file), 0);
  ASSERT_EQ(::stat(address_.socket.c_str(), &socket), 0);
  EXPECT_EQ(file.st_mode & 07777, 0640U);
  EXPECT_EQ(file.st_gid, socket.st_gid);
  EXPECT_EQ(viewer_.size(), 48U);
  EXPECT_EQ(operator_.size(), 48U);
  EXPECT_NE(viewer_, operator_);
  // On loopback too, nothing is watched or steered without a token.
  EXPECT_EQ(get(port_, "/api/session").json_body()["role"], "none");
  EXPECT_EQ(get(port_, "/api/state?bench=0").status, 401);
  EXPECT_EQ(get(port_, "/api/events?bench=0").status, 401);
  EXPECT_EQ(post(port_, "/api/pause?bench=0", "{}").status, 401);
  EXPECT_EQ(post(port_, "/api/login", json{{"token", ""}}.dump()).status, 401);
  EXPECT_EQ(get(port_, "/api/state?bench=0", bearer(viewer_)).status, 200);
  EXPECT_EQ(post(port_, "/api/pause?bench=0", "{}", bearer(viewer_) + console_headers).status, 403);
  const HttpReply op = op_post("/api/pause?bench=0", "{}");
  EXPECT_EQ(op.status, 400);
  EXPECT_THAT(op.json_body()["error"].get<std::string>(), HasSubstr("no campaign is running"));
  // A later start reads the same file and makes nothing new.
  const std::string first_operator = operator_;
  web_.reset();
  start_web();
  EXPECT_EQ(tokens_line_, "tokens: " + token_file().string());
  EXPECT_EQ(operator_, first_operator);
  EXPECT_EQ(op_post("/api/pause?bench=0", "{}").status, 400);
  web_.reset();
  // A file that others could read, that is a link, or that is no file, is refused.
  const auto refused = [&](const fs::path& file) {
    const test_process::RunResult r =
        test_process::run({BENCH_EXECUTABLE, "web", "--listen", "127.0.0.1:0", "--daemon",
                           address_.socket, "--token-file", file.string()});
    EXPECT_EQ(r.exit_code, 2) << file;
    return r.err;
  };
  fs::permissions(token_file(), fs::perms::others_read, fs::perm_options::add);
  EXPECT_THAT(refused(token_file()), HasSubstr("has mode 0644"));
  fs::permissions(token_file(), fs::perms::others_read, fs::perm_options::remove);
  fs::create_symlink(token_file(), dir_ / "link.yaml");
  EXPECT_THAT(refused(dir_ / "link.yaml"), HasSubstr("is a symbolic link"));
  fs::create_directory(dir_ / "folder.yaml");
  EXPECT_THAT(refused(dir_ / "folder.yaml"), HasSubstr("is not a regular file"));
  // Without --config or --token-file, the file is $XDG_CONFIG_HOME/bench/web-tokens.yaml.
  ::setenv("XDG_CONFIG_HOME", (dir_ / "home").c_str(), 1);
  test_process::Child web(
      {BENCH_EXECUTABLE, "web", "--listen", "127.0.0.1:0", "--daemon", address_.socket});
  ASSERT_TRUE(web.read_line(20s));
  EXPECT_EQ(web.read_line(5s),
            "tokens: new ones in " + (dir_ / "home/bench/web-tokens.yaml").string());
}

TEST_F(WebConsole, TokensDecideWhoMayWatchAndWhoMayControl) {
  start_daemon();
  start_web(token_config());
  // The page itself holds nothing: it loads, and asks for a token.
  EXPECT_EQ(get(port_, "/").status, 200);
  EXPECT_EQ(get(port_, "/api/session").json_body()["role"], "none");
  EXPECT_EQ(get(port_, "/api/state?bench=0").status, 401);
  EXPECT_EQ(get(port_, "/api/events?bench=0").status, 401);
  EXPECT_EQ(post(port_, "/api/pause?bench=0", "{}").status, 401);
  EXPECT_EQ(get(port_, "/api/state?bench=0", bearer("wrong-token-0123456789")).status, 401);

  // A viewer watches and cannot control.
  const HttpReply state = get(port_, "/api/state?bench=0", bearer(viewer_token));
  EXPECT_EQ(state.status, 200);
  EXPECT_EQ(state.json_body()["bench"], "bench");
  const HttpReply pause =
      post(port_, "/api/pause?bench=0", "{}",
           bearer(viewer_token) + "X-Bench-Console: 1\r\nContent-Type: application/json\r\n");
  EXPECT_EQ(pause.status, 403);
  EXPECT_THAT(pause.json_body()["error"].get<std::string>(), HasSubstr("viewer cannot control"));
  // The operator's request reaches the daemon, which says why it does nothing.
  const HttpReply op =
      post(port_, "/api/pause?bench=0", "{}",
           bearer(operator_token) + "X-Bench-Console: 1\r\nContent-Type: application/json\r\n");
  EXPECT_EQ(op.status, 400);
  EXPECT_THAT(op.json_body()["error"].get<std::string>(), HasSubstr("no campaign is running"));

  // Signing in sets an HttpOnly, same-site cookie, which then reads the pages.
  EXPECT_EQ(post(port_, "/api/login", json{{"token", "wrong-token-0123456789"}}.dump()).status,
            401);
  const HttpReply login = post(port_, "/api/login", json{{"token", viewer_token}}.dump());
  EXPECT_EQ(login.status, 200);
  EXPECT_THAT(login.head, HasSubstr("Set-Cookie: bench_token=" + viewer_token +
                                    "; Path=/; HttpOnly; SameSite=Strict"));
  EXPECT_EQ(get(port_, "/api/state?bench=0", "Cookie: bench_token=" + viewer_token + "\r\n").status,
            200);
  // A cookie is never enough to control: a control request needs the console's header too.
  EXPECT_EQ(post(port_, "/api/pause?bench=0", "{}",
                 "Cookie: bench_token=" + operator_token + "\r\nContent-Type: application/json\r\n")
                .status,
            403);
}

TEST_F(WebConsole, OperatorPlansSubmitsCancelsAndAborts) {
  start_daemon();
  start_web();
  const HttpReply files = op_get("/api/campaigns?bench=0");
  EXPECT_THAT(files.json_body()["files"], testing::Contains("paper-table1.yaml"));
  // The plan comes from the daemon's validation and queues nothing.
  const HttpReply plan = op_post("/api/plan?bench=0", R"({"file": "paper-table1.yaml"})");
  ASSERT_EQ(plan.status, 200) << plan.body;
  EXPECT_EQ(plan.json_body()["campaign"], "paper-table1");
  EXPECT_EQ(plan.json_body()["plan"]["units"], 15);
  EXPECT_EQ(call({{"call", "list"}})["queue"].size(), 0U);
  // Two submissions: the second is cancelled while the first runs, which is then aborted.
  const HttpReply first = op_post("/api/submit?bench=0", R"({"file": "paper-table1.yaml"})");
  ASSERT_EQ(first.status, 200) << first.body;
  const HttpReply second = op_post("/api/submit?bench=0", R"({"file": "paper-table2.yaml"})");
  ASSERT_EQ(second.status, 200) << second.body;
  const json id = second.json_body()["queue_id"];
  const HttpReply cancel = op_post("/api/cancel?bench=0", json{{"queue_id", id}}.dump());
  ASSERT_EQ(cancel.status, 200) << cancel.body;
  EXPECT_EQ(cancel.json_body()["cancelled"], id);
  const HttpReply again = op_post("/api/cancel?bench=0", json{{"queue_id", id}}.dump());
  EXPECT_EQ(again.status, 400);
  EXPECT_THAT(again.json_body()["error"].get<std::string>(), HasSubstr("benchd refused"));
  wait_status([](const json& s) { return s["state"] == "running"; }, 60s);
  EXPECT_EQ(op_post("/api/abort?bench=0", "{}").status, 200);
  const json aborted = wait_finished(first.json_body()["queue_id"].get<std::int64_t>(), 60s);
  EXPECT_EQ(aborted["outcome"], "aborted");
  // The history page's durations: the campaign's, as results gives them.
  const json results = call({{"call", "results"}, {"campaign_id", aborted["campaign_id"]}});
  EXPECT_EQ(aborted["bench_duration_s"], results["bench_duration_s"]);
  EXPECT_EQ(aborted["wall_duration_s"], results["wall_duration_s"]);
  EXPECT_GT(aborted["bench_duration_s"].get<double>(), 0.0);
  const json cancelled = wait_finished(id.get<std::int64_t>(), 10s);
  EXPECT_EQ(cancelled["campaign_id"], nullptr);
  // The history links the report by the console's URL; neither it nor a file missing from the
  // report names benchd's folders.
  const std::string campaign = std::to_string(aborted["campaign_id"].get<std::int64_t>());
  const HttpReply history = op_get("/api/results?bench=0&campaign_id=" + campaign);
  ASSERT_EQ(history.status, 200);
  EXPECT_EQ(history.json_body()["report"], "/reports/0/" + campaign + "/");
  EXPECT_THAT(history.body, testing::Not(HasSubstr(dir_.string())));
  EXPECT_EQ(op_get("/reports/0/" + campaign + "/").status, 200);
  const HttpReply missing = op_get("/reports/0/" + campaign + "/missing.html");
  EXPECT_EQ(missing.status, 404);
  EXPECT_THAT(missing.body, testing::Not(HasSubstr(dir_.string())));
}

TEST_F(WebConsole, RefusesCrossSiteRequests) {
  start_daemon();
  start_web();
  const std::string cookie = "Cookie: bench_token=" + operator_ + "\r\n";
  // What a form on another site can send: no custom header, a form's content type.
  const HttpReply form = post(port_, "/api/abort?bench=0", "x=1",
                              cookie + "Content-Type: application/x-www-form-urlencoded\r\n");
  EXPECT_EQ(form.status, 403);
  EXPECT_THAT(form.json_body()["error"].get<std::string>(), HasSubstr("X-Bench-Console"));
  EXPECT_EQ(post(port_, "/api/abort?bench=0", "x=1",
                 cookie + "X-Bench-Console: 1\r\nContent-Type: text/plain\r\n")
                .status,
            415);
  // A preflight is refused, and nothing in it grants another origin anything (civetweb would
  // answer it itself, granting every origin every header).
  const HttpReply preflight = http_exchange(
      port_,
      "OPTIONS /api/pause?bench=0 HTTP/1.1\r\nHost: 127.0.0.1\r\nOrigin: http://127.0.0.1:1\r\n"
      "Access-Control-Request-Method: POST\r\n"
      "Access-Control-Request-Headers: content-type, x-bench-console\r\n\r\n");
  EXPECT_EQ(preflight.status, 403);
  EXPECT_THAT(preflight.head, testing::Not(HasSubstr("Access-Control-Allow")));
  // A control request that a browser says comes from another origin, or from a page of none (a
  // file, a sandbox), is refused with the operator's cookie and the console's headers.
  const std::string own = "http://127.0.0.1:" + std::to_string(port_);
  for (const std::string& from :
       {std::string("Origin: http://127.0.0.1:1\r\n"), std::string("Origin: null\r\n"),
        std::string("Origin: http://localhost:") + std::to_string(port_) + "\r\n",
        std::string("Origin: https://127.0.0.1:") + std::to_string(port_) + "\r\n",
        "Origin: " + own + "\r\nSec-Fetch-Site: same-site\r\n",
        std::string("Sec-Fetch-Site: cross-site\r\n")}) {
    const HttpReply r = post(port_, "/api/pause?bench=0", "{}", cookie + console_headers + from);
    EXPECT_EQ(r.status, 403) << from;
    EXPECT_THAT(r.json_body()["error"].get<std::string>(), HasSubstr("its own pages only")) << from;
  }
  EXPECT_EQ(get(port_, "/api/state?bench=0", cookie + "Sec-Fetch-Site: same-site\r\n").status, 403);
  // The console's own page is answered (benchd then says why it does nothing): its Origin is
  // the Host it asks.
  const HttpReply same = http_exchange(
      port_, "POST /api/pause?bench=0 HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port_) +
                 "\r\n" + cookie + console_headers + "Origin: " + own +
                 "\r\nSec-Fetch-Site: same-origin\r\nContent-Length: 2\r\n\r\n{}");
  EXPECT_EQ(same.status, 400);
  EXPECT_THAT(same.json_body()["error"].get<std::string>(), HasSubstr("no campaign is running"));
  // Every response forbids framing and sniffing.
  const HttpReply page = get(port_, "/");
  EXPECT_THAT(page.head, HasSubstr("X-Frame-Options: DENY"));
  EXPECT_THAT(page.head, HasSubstr("Content-Security-Policy: default-src 'self'"));
}

TEST_F(WebConsole, ServesOnlyItsOwnFiles) {
  start_daemon();
  start_web();
  for (const std::string path :
       {"/../../../../etc/passwd", "/assets/../../../../etc/passwd",
        "/assets/%2e%2e/%2e%2e/etc/passwd", "/reports/0/1/../../../../etc/passwd",
        "/reports/0/1/%2e%2e/%2e%2e/%2e%2e/etc/passwd", "/reports/0/1/..%2f..%2f..%2fetc%2fpasswd",
        "//etc/passwd", "/assets/console.js%00.html",
        "/reports/0/1/figures/../../../../../etc/passwd", "/reports/0/1/.hidden",
        "/%2fetc%2fpasswd", "/assets/chart.js/../../../etc/passwd"}) {
    Connection c(port_);
    ASSERT_TRUE(
        c.send("GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + bearer(operator_) + "\r\n"));
    const std::string raw = c.receive(10s);
    EXPECT_THAT(raw, testing::Not(HasSubstr("root:"))) << path;
    const HttpReply r = parse_reply(raw);
    EXPECT_TRUE(r.status == 0 || r.status == 400 || r.status == 404) << path << ": " << r.status;
  }
  EXPECT_EQ(get(port_, "/assets/console.js").status, 200);
  EXPECT_THAT(get(port_, "/assets/chart.js").head, HasSubstr("text/javascript"));
  // A report that is not there names no folder of benchd's.
  const HttpReply missing = op_get("/reports/0/99/report.html");
  EXPECT_NE(missing.status, 200);
  EXPECT_THAT(missing.body, testing::Not(HasSubstr(dir_.string())));
}

TEST_F(WebConsole, RefusesBadRequestBodies) {
  start_daemon();
  start_web();
  const auto error_of = [](const HttpReply& r) {
    return r.json_body().value("error", std::string());
  };
  const HttpReply huge = op_post("/api/pause?bench=0", std::string(100000, ' '));
  EXPECT_EQ(huge.status, 413);
  EXPECT_THAT(error_of(huge), HasSubstr("longer than 65536 bytes"));
  const HttpReply latin1 = op_post("/api/submit?bench=0", "{\"file\": \"caf\xe9.yaml\"}");
  EXPECT_EQ(latin1.status, 400);
  EXPECT_THAT(error_of(latin1), HasSubstr("invalid UTF-8 byte 0xe9 at byte offset 13"));
  const HttpReply twice =
      op_post("/api/submit?bench=0", R"({"file": "paper-table1.yaml", "file": "x.yaml"})");
  EXPECT_EQ(twice.status, 400);
  EXPECT_THAT(error_of(twice), HasSubstr("repeats the key 'file'"));
  EXPECT_EQ(op_post("/api/submit?bench=0", "[1]").status, 400);
  EXPECT_EQ(op_post("/api/submit?bench=0", "{\"file\":").status, 400);
  const HttpReply unknown = op_post("/api/pause?bench=0", R"({"force": true})");
  EXPECT_THAT(error_of(unknown), HasSubstr("takes no key 'force'"));
  // A campaign not among the folder's files, however it is spelled, is not read.
  for (const std::string file : {"../../etc/passwd", "/etc/passwd", "paper-table1.yaml/..", ""}) {
    const HttpReply r = op_post("/api/plan?bench=0", json{{"file", file}}.dump());
    EXPECT_EQ(r.status, 404) << file;
    EXPECT_THAT(error_of(r), HasSubstr("no campaign file")) << file;
  }
  EXPECT_EQ(op_post("/api/cancel?bench=0", R"({"queue_id": "1"})").status, 400);
  EXPECT_EQ(op_get("/api/state?bench=7").status, 404);
  EXPECT_EQ(op_get("/api/state?bench=-1").status, 400);
  EXPECT_EQ(http_exchange(port_,
                          "POST /api/pause HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Bench-Console: 1\r\n" +
                              bearer(operator_) +
                              "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
                              "2\r\n{}\r\n0\r\n\r\n")
                .status,
            411);
}

TEST_F(WebConsole, ClientsThatNeverFinishStallNoOne) {
  start_daemon();
  start_web("request_timeout_s: 2\n");
  // Forty connections that start a request and never finish it, and forty that say nothing.
  std::vector<std::unique_ptr<Connection>> slow;
  for (int i = 0; i < 80; ++i) {
    slow.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(slow.back()->connected());
    if (i % 2 == 0) {
      ASSERT_TRUE(slow.back()->send("GET /api/state?bench=0 HTTP/1.1\r\nHost: x\r\n"));
    }
  }
  // The others are served all the while. Within the request timeout (2 s) a request may wait
  // for a thread that a slow client holds; past it, those threads are free again.
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(get(port_, "/api/session").status, 200);
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, 8s);
  // And every slow connection is closed by the server.
  for (const auto& c : slow) {
    bool closed = false;
    c->receive(6s, "", &closed);
    EXPECT_TRUE(closed);
  }
}

TEST_F(WebConsole, TrickledBodiesHoldNoThread) {
  start_daemon();
  // 1 stream and 16 spare threads: 30 tricklers would hold every one of them.
  start_web("max_streams: 1\nrequest_timeout_s: 1\n");
  // Control requests without a token, and sign-ins, each declaring a body of 1000 bytes and
  // sending one byte now and then, within every read's timeout (1 s).
  std::vector<std::unique_ptr<Connection>> controls, logins;
  const std::string head =
      "HTTP/1.1\r\nHost: 127.0.0.1\r\n" + console_headers + "Content-Length: 1000\r\n\r\n{";
  for (int i = 0; i < 30; ++i) {
    controls.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(controls.back()->send("POST /api/pause?bench=0 " + head));
  }
  for (int i = 0; i < 10; ++i) {
    logins.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(logins.back()->send("POST /api/login " + head));
  }
  std::atomic<bool> done{false};
  std::thread trickle([&] {
    while (!done) {
      for (const auto* group : {&controls, &logins})
        for (const auto& c : *group)
          c->send(" ");
      std::this_thread::sleep_for(200ms);  // the attack's pace, not a wait for a state
    }
  });
  // The others are served all the while.
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(get(port_, "/api/session").status, 200);
  // A control request without a token is refused before its body is read, and closed at once.
  for (const auto& c : controls) {
    bool closed = false;
    const HttpReply r = parse_reply(c->receive(5s, "", &closed));
    EXPECT_EQ(r.status, 401);
    EXPECT_TRUE(closed);
  }
  // A sign-in's body must arrive within request_timeout_s.
  for (const auto& c : logins) {
    bool closed = false;
    const HttpReply r = parse_reply(c->receive(6s, "", &closed));
    EXPECT_EQ(r.status, 408);
    EXPECT_THAT(r.body, HasSubstr("did not arrive within 1 s"));
    EXPECT_TRUE(closed);
  }
  done = true;
  trickle.join();
}

TEST_F(WebConsole, EventStreamsAreCappedAndEndWithTheirPage) {
  start_daemon();
  start_web("max_streams: 2\n");
  std::vector<std::unique_ptr<Connection>> pages;
  for (int i = 0; i < 2; ++i) {
    pages.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(pages.back()->send("GET /api/events?bench=0 HTTP/1.1\r\nHost: 127.0.0.1\r\n" +
                                   bearer(viewer_) + "\r\n"));
    const std::string first = pages.back()->receive(10s, "\n\n");
    EXPECT_THAT(first, HasSubstr("text/event-stream"));
    EXPECT_THAT(first, HasSubstr("event: update\ndata: {"));
  }
  const HttpReply third = get(port_, "/api/events?bench=0", bearer(viewer_));
  EXPECT_EQ(third.status, 503);
  EXPECT_THAT(third.json_body()["error"].get<std::string>(), HasSubstr("at most 2 open pages"));
  // A page that closes frees its place at the stream's next write (within a poll).
  pages.pop_back();
  bool served = false;
  for (int i = 0; i < 50 && !served; ++i) {
    Connection c(port_);
    c.send("GET /api/events?bench=0 HTTP/1.1\r\nHost: 127.0.0.1\r\n" + bearer(viewer_) + "\r\n");
    served = c.receive(2s, "event: update").find("event: update") != std::string::npos;
    if (!served) std::this_thread::sleep_for(100ms);
  }
  EXPECT_TRUE(served);
}

TEST_F(WebConsole, ShowsADaemonThatStopsAnsweringAndReconnects) {
  start_daemon();
  start_web("poll_s: 0.2\n");
  const auto reachable = [this] { return op_get("/api/state?bench=0").json_body()["reachable"]; };
  for (int i = 0; i < 50 && reachable() != true; ++i)
    std::this_thread::sleep_for(100ms);
  ASSERT_EQ(reachable(), true);
  // Stopped (SIGSTOP), benchd accepts connections and answers nothing: bench web gives up on
  // each status after 3 s and says since when it is unreachable.
  ::kill(benchd_->pid(), SIGSTOP);
  const double stopped_ms =
      static_cast<double>(std::chrono::duration_cast<std::chrono::milliseconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count());
  json state;
  for (int i = 0; i < 100; ++i) {
    state = op_get("/api/state?bench=0").json_body();
    if (state["reachable"] == false) break;
    std::this_thread::sleep_for(100ms);
  }
  ::kill(benchd_->pid(), SIGCONT);
  ASSERT_EQ(state["reachable"], false) << state.dump();
  EXPECT_THAT(state["unreachable_why"].get<std::string>(), HasSubstr("did not answer within"));
  // Said without the daemon's folders (its socket is in its data folder).
  EXPECT_THAT(state["unreachable_why"].get<std::string>(), testing::Not(HasSubstr(dir_.string())));
  // Since the first status that went unanswered: at most one poll before the stop.
  EXPECT_NEAR(state["unreachable_since_ms"].get<double>(), stopped_ms, 1000.0);
  // The page is served all the while, and the bench is back by itself.
  for (int i = 0; i < 100 && reachable() != true; ++i)
    std::this_thread::sleep_for(100ms);
  EXPECT_EQ(reachable(), true);
}

TEST_F(WebConsole, ServesHttpsWithTheConfiguredCertificate) {
  start_daemon();
  const fs::path pem = make_certificate();
  start_web("request_timeout_s: 2\n", {"--certificate", pem.string()});
  EXPECT_THAT(url_, testing::StartsWith("https://127.0.0.1:"));
  // Clients that never finish their handshake (silent, or sending bytes that are no TLS) hold
  // nobody up and are closed once the handshake's time (request_timeout_s) is out.
  std::vector<std::unique_ptr<Connection>> stalled;
  for (int i = 0; i < 20; ++i) {
    stalled.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(stalled.back()->connected());
    if (i % 2 == 0) {
      ASSERT_TRUE(stalled.back()->send(std::string("\x16\x03\x01\x02\x00\x01", 6)));
    }
  }
  // Plain HTTP on the TLS port gets no page.
  EXPECT_NE(get(port_, "/api/session").status, 200);
  const test_process::RunResult fetched = test_process::run(
      {"/usr/bin/python3", "-c",
       "import ssl, sys, urllib.request\n"
       "c = ssl.create_default_context(cafile=sys.argv[2])\n"
       "c.check_hostname = False\n"
       "print(urllib.request.urlopen(sys.argv[1] + 'api/session', context=c).read().decode())",
       url_, (dir_ / "cert.pem").string()});
  ASSERT_EQ(fetched.exit_code, 0) << fetched.err;
  EXPECT_THAT(fetched.out, HasSubstr("\"ok\":true"));
  for (const auto& c : stalled) {
    bool closed = false;
    c->receive(6s, "", &closed);
    EXPECT_TRUE(closed);
  }
}

TEST_F(WebConsole, OneClientCannotHoldTheHttpsListener) {
  start_daemon();
  const fs::path pem = make_certificate();
  // At most 2 + 16 + 64 = 82 connections at once, 24 of them from one client; a handshake may
  // take 10 s.
  start_web("max_streams: 2\n", {"--certificate", pem.string()});
  // One client (127.0.0.1) opens more connections than the listener holds, and says nothing.
  std::vector<std::unique_ptr<Connection>> idle;
  for (int i = 0; i < 100; ++i) {
    idle.push_back(std::make_unique<Connection>(port_));
    ASSERT_TRUE(idle.back()->connected());
  }
  // Those over its share are closed at once; its 24 wait for their handshake's time.
  const auto closed_now = [&] {
    int n = 0;
    for (const auto& c : idle) {
      bool closed = false;
      c->receive(10ms, "", &closed);
      n += closed ? 1 : 0;
    }
    return n;
  };
  int closed = closed_now();
  for (int i = 0; i < 100 && closed < 76; ++i)
    closed = closed_now();
  EXPECT_EQ(closed, 76);
  // Another client (127.0.0.2) is served meanwhile.
  const test_process::RunResult fetched = test_process::run(
      {"/usr/bin/python3", "-c",
       "import http.client, ssl, sys\n"
       "c = ssl.create_default_context(cafile=sys.argv[2])\n"
       "c.check_hostname = False\n"
       "h = http.client.HTTPSConnection('127.0.0.1', int(sys.argv[1]), context=c, timeout=10,\n"
       "                                 source_address=('127.0.0.2', 0))\n"
       "h.request('GET', '/api/session')\n"
       "print(h.getresponse().read().decode())",
       std::to_string(port_), (dir_ / "cert.pem").string()});
  ASSERT_EQ(fetched.exit_code, 0) << fetched.err;
  EXPECT_THAT(fetched.out, HasSubstr("\"ok\":true"));
}

TEST_F(WebConsole, ListensAndReachesDaemonsOnIpv6) {
  const std::string token = "daemon-token-0123456789";
  start_benchd(daemon_config(source_dir + "/configs/bench.sim.yaml",
                             "tcp: {address: '::1', port: 0, token: " + token + "}\n"),
               true);
  const std::optional<std::string> tcp = benchd_->read_line(5s);
  ASSERT_TRUE(tcp);
  ASSERT_THAT(*tcp, testing::StartsWith("tcp [::1]:"));
  const std::string daemon = tcp->substr(4);
  // The address benchd prints is the one `bench --tcp` takes.
  const test_process::RunResult status =
      test_process::run({BENCH_EXECUTABLE, "status", "--tcp", daemon, "--token", token, "--json"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_THAT(status.out, HasSubstr("\"state\""));
  // bench web on [::1] over that daemon's [::1] listener.
  test_process::Child web({BENCH_EXECUTABLE, "web", "--listen", "[::1]:0", "--daemon", daemon,
                           "--token", token, "--token-file", token_file().string()});
  const std::optional<std::string> line = web.read_line(20s);
  ASSERT_TRUE(line);
  ASSERT_THAT(*line, testing::StartsWith("web http://[::1]:"));
  const std::string text = "\n" + test_text::read_text(token_file());
  const test_process::RunResult state = test_process::run(
      {"/usr/bin/python3", "-c",
       "import json, sys, time, urllib.request\n"
       "r = urllib.request.Request(sys.argv[1] + 'api/state?bench=0',\n"
       "                           headers={'Authorization': 'Bearer ' + sys.argv[2]})\n"
       "for _ in range(100):\n"
       "    s = json.loads(urllib.request.urlopen(r, timeout=10).read())\n"
       "    if s['reachable']: break\n"
       "    time.sleep(0.1)\n"
       "print(json.dumps(s))",
       line->substr(4), token_in(text, "operator_token")});
  ASSERT_EQ(state.exit_code, 0) << state.err;
  EXPECT_THAT(state.out, HasSubstr("\"reachable\": true"));
  // A bare IPv6 address, its colons unbracketed, is refused with how to write it.
  const test_process::RunResult bare =
      test_process::run({BENCH_EXECUTABLE, "web", "--listen", "::1:8080", "--daemon", daemon});
  EXPECT_EQ(bare.exit_code, 2);
  EXPECT_THAT(bare.err, HasSubstr("[::1]:PORT"));
}

}  // namespace
