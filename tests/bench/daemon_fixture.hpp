// What the benchd tests share: benchd and bench devsim as processes in a scratch directory,
// the control API, and faults injected the way a third party would (the simulators' Modbus
// control registers, devsim's --control input).
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <modbus.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include "bench/daemon/api_client.hpp"
#include "procedures/campaign.hpp"
#include "tests/process.hpp"
#include "tests/text.hpp"

namespace daemon_test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

const std::string source_dir = BENCH_SOURCE_DIR;

// The simulators' fault block (docs/device-profiles.md "Simulator control").
constexpr int fault_kind_register = 0xFF00;
constexpr int fault_silent = 1;

// A connection to benchd's control API as any client could open one, bytes in and lines out,
// every wait bounded: for the connection limits and the soak's idle clients.
class RawClient {
 public:
  /// Connects to the Unix socket `path`, or to TCP 127.0.0.1:`port` when `port` is not empty,
  /// from the loopback address `from` when given (another peer: 127.0.0.2 ...).
  explicit RawClient(const std::string& path, const std::string& port = "",
                     const std::string& from = "") {
    if (port.empty()) {
      fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
      sockaddr_un a{};
      a.sun_family = AF_UNIX;
      path.copy(a.sun_path, sizeof a.sun_path - 1);
      connected_ = ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    } else {
      fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_port = htons(static_cast<std::uint16_t>(std::stoi(port)));
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      sockaddr_in source{};
      source.sin_family = AF_INET;
      const bool bound =
          from.empty() ||
          (::inet_pton(AF_INET, from.c_str(), &source.sin_addr) == 1 &&
           ::bind(fd_, reinterpret_cast<const sockaddr*>(&source), sizeof source) == 0);
      connected_ = bound && ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
    }
  }
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawClient(RawClient&& o) noexcept : fd_(std::exchange(o.fd_, -1)), connected_(o.connected_) {}
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;
  RawClient& operator=(RawClient&&) = delete;

  bool connected() const noexcept { return connected_; }

  void send(const std::string& bytes) const {
    ASSERT_EQ(::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL),
              static_cast<ssize_t>(bytes.size()));
  }

  /// The next line, without its '\n'; none when the connection ends first (closed) or after
  /// `timeout` (closed() tells them apart).
  std::optional<std::string> line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto end = input_.find('\n');
      if (end != std::string::npos) {
        std::string text = input_.substr(0, end);
        input_.erase(0, end + 1);
        return text;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd p{fd_, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) {
        return std::nullopt;
      }
      char chunk[4096];
      const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) {
        closed_ = true;
        return std::nullopt;
      }
      input_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  /// Everything the peer sends until it closes the connection (a last line without its end
  /// included), or what came within `timeout`.
  std::string rest(std::chrono::milliseconds timeout) {
    std::string all;
    while (const std::optional<std::string> next = line(timeout))
      all += *next + '\n';
    all += input_;
    input_.clear();
    return all;
  }

  /// Whether the daemon has closed the connection (seen by line()).
  bool closed() const noexcept { return closed_; }

  /// One request and its reply, within `timeout`; null when none came.
  json request(const json& r, std::chrono::milliseconds timeout) {
    send(r.dump() + "\n");
    const std::optional<std::string> reply = line(timeout);
    return reply ? json::parse(*reply) : json();
  }

 private:
  int fd_ = -1;
  bool connected_ = false;
  bool closed_ = false;
  std::string input_;
};

class BenchdFixture : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        fs::temp_directory_path() / ("benchd-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::create_directory_symlink(source_dir + "/configs/devices", dir_ / "devices");
  }
  void TearDown() override {
    benchd_.reset();
    devsim_.reset();
    fs::remove_all(dir_);
  }

  /// The speed-up devsim and benchd share.
  explicit BenchdFixture(double time_scale = 50.0) : time_scale_(time_scale) {}

  // bench devsim on free ports, reading IMU fault commands on its stdin.
  void start_devsim() {
    devsim_ = std::make_unique<test_process::Child>(
        std::vector<std::string>{BENCH_EXECUTABLE, "devsim", "--bench",
                                 source_dir + "/configs/bench.sim.yaml", "--time-scale",
                                 std::to_string(time_scale_), "--control", "--json"},
        true);
    for (int i = 0; i < 4; ++i) {
      const std::optional<std::string> line = devsim_->read_line(20s);
      ASSERT_TRUE(line) << "devsim printed " << i << " endpoint lines";
      const json e = json::parse(*line);
      const std::string address = e["address"];
      ports_[e["device"]] = address.substr(address.rfind(':') + 1);
    }
  }

  // configs/bench.devsim.yaml on devsim's ports, with a 30 s chamber stability time.
  fs::path devsim_bench() {
    std::string text = test_text::read_text(source_dir + "/configs/bench.devsim.yaml");
    const auto replace = [&text](const std::string& from, const std::string& to) {
      const auto at = text.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      text.replace(at, from.size(), to);
    };
    replace("127.0.0.1:15021", "127.0.0.1:" + ports_["turntable"]);
    replace("127.0.0.1:15022", "127.0.0.1:" + ports_["chamber"]);
    replace("127.0.0.1:15023", "127.0.0.1:" + ports_["power"]);
    replace("127.0.0.1:29536", "127.0.0.1:" + ports_["imu"]);
    replace("stable_time_s: 300", "stable_time_s: 30");
    const fs::path file = dir_ / "bench.yaml";
    test_text::write_text(file, text);
    return file;
  }

  fs::path daemon_config(const std::string& bench, const std::string& extra = "") {
    const fs::path file = dir_ / "benchd.yaml";
    test_text::write_text(file, "bench: " + bench + "\ndata_dir: data\n" + extra);
    return file;
  }

  // The daemon against devsim: suspensions clear after 20 s of bench time, probed every 2 s.
  fs::path devsim_daemon_config() {
    return daemon_config(devsim_bench().string(), "time_scale: " + std::to_string(time_scale_) +
                                                      "\nsuspend: {clear_s: 20, probe_s: 2}\n");
  }

  /// \param quiet  its standard error discarded: benchd logs there too, and a long run logs more
  /// than a pipe holds (64 KiB) while nobody reads it, which would block the daemon at its next
  /// log line; DATA_DIR/benchd.log keeps every line.
  /// \param environment  NAME=VALUE settings benchd runs with besides the test's own
  void start_benchd(const fs::path& config, bool quiet = false,
                    const std::vector<std::string>& environment = {}) {
    std::vector<std::string> args{BENCHD_EXECUTABLE, "--config", config.string()};
    if (quiet) {
      args = {"/bin/sh", "-c", "exec \"$0\" --config \"$1\" 2>/dev/null", BENCHD_EXECUTABLE,
              config.string()};
    }
    if (!environment.empty()) {
      // env(1) executes benchd in its own process: the child's pid stays benchd's.
      std::vector<std::string> with{"/usr/bin/env"};
      with.insert(with.end(), environment.begin(), environment.end());
      args.insert(args.begin(), with.begin(), with.end());
    }
    benchd_ = std::make_unique<test_process::Child>(std::move(args));
    const std::optional<std::string> line = benchd_->read_line(20s);
    ASSERT_TRUE(line) << "benchd printed no socket line";
    ASSERT_THAT(*line, testing::StartsWith("socket "));
    address_.socket = line->substr(7);
  }

  json call(const json& request) { return bench::daemon::call_daemon(address_, request); }

  /// One raw line over the Unix socket (call() would send valid JSON) and the reply's line;
  /// empty when none came within 10 s.
  std::string raw_call(const std::string& line) const {
    RawClient client(address_.socket);
    client.send(line + "\n");
    return client.line(std::chrono::seconds(10)).value_or("");
  }

  // The submit request `bench submit FILE` sends: the file's path and the texts of the files it
  // reads (FILE is absolute).
  static json submit_request(const std::string& file) {
    return bench::daemon::submit_request(file);
  }

  // Polls the status until `done` holds; fails the test after `timeout`.
  json wait_status(const std::function<bool(const json&)>& done, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    json s;
    while (std::chrono::steady_clock::now() < deadline) {
      s = call({{"call", "status"}});
      if (done(s)) return s;
      std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << "status never came: " << s.dump();
    return s;
  }

  // The text of `file` once its writer has ended a line in it: benchd runs its notification
  // command after it has closed the queue entry, so the entry finished does not mean the
  // command has written yet.
  std::string wait_text(const fs::path& file, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::string text;
    while (std::chrono::steady_clock::now() < deadline) {
      text = test_text::read_text(file);
      if (!text.empty() && text.back() == '\n') return text;
      std::this_thread::sleep_for(50ms);
    }
    ADD_FAILURE() << file << " was never written: '" << text << "'";
    return text;
  }

  // The queue entry once it has finished.
  json wait_finished(std::int64_t queue_id, std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    json entry;
    while (std::chrono::steady_clock::now() < deadline) {
      const json list = call({{"call", "list"}});
      for (const json& e : list["queue"]) {
        if (e["queue_id"] == queue_id) entry = e;
      }
      if (entry.is_object() && entry["state"] == "finished") return entry;
      std::this_thread::sleep_for(100ms);
    }
    ADD_FAILURE() << "entry " << queue_id << " did not finish: " << entry.dump();
    return entry;
  }

  static bool at_trial(const json& s, int done) {
    return s["state"] == "running" && s["progress"]["units_done"].get<int>() >= done;
  }

  // Runs `op` on a Modbus connection to a simulator (unit 1).
  void with_modbus(const std::string& device, const std::function<void(modbus_t*)>& op) {
    modbus_t* ctx = modbus_new_tcp("127.0.0.1", std::stoi(ports_[device]));
    ASSERT_NE(ctx, nullptr);
    modbus_set_slave(ctx, 1);
    if (modbus_connect(ctx) == 0) {
      op(ctx);
    } else {
      ADD_FAILURE() << device << ": " << modbus_strerror(errno);
    }
    modbus_close(ctx);
    modbus_free(ctx);
  }

  // Writes a simulator's fault block (kind, parameter, count 0: until cleared).
  void modbus_fault(const std::string& device, int kind) {
    with_modbus(device, [kind](modbus_t* ctx) {
      const std::uint16_t block[3] = {static_cast<std::uint16_t>(kind), 0, 0};
      EXPECT_EQ(modbus_write_registers(ctx, fault_kind_register, 3, block), 3)
          << modbus_strerror(errno);
    });
  }

  // The turntable made safe: the simulator holds the bench's stop command for every axis (mode
  // abort, configs/devices/turntable-3axis.yaml), and the status shows no axis moving.
  void expect_stopped(const json& status) {
    const json& table = status["devices"]["turntable"];
    ASSERT_EQ(table["moving"].size(), 3U) << status.dump();
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_FALSE(table["moving"][i].get<bool>()) << status.dump();
    with_modbus("turntable", [](modbus_t* ctx) {
      for (const int mode_register : {3, 15, 27}) {  // outer, middle, inner .mode
        std::uint16_t mode = 0;
        EXPECT_EQ(modbus_read_registers(ctx, mode_register, 1, &mode), 1);
        EXPECT_EQ(static_cast<std::int16_t>(mode), -1) << "register " << mode_register;
      }
    });
  }

  // Every stored trial of a campaign once, in order, and each PASS.
  static void expect_every_trial_once(const json& results, std::size_t trials) {
    std::multiset<int> indices;
    for (const json& t : results["trials"]) {
      indices.insert(t["trial_index"].get<int>());
      EXPECT_EQ(t["outcome"], "PASS") << t.dump();
      EXPECT_EQ(t["lost_samples"], 0) << t.dump();
      EXPECT_THAT(t["recording"].get<std::string>(),
                  testing::Not(testing::HasSubstr("interrupted")));
    }
    std::multiset<int> expected;
    for (std::size_t i = 0; i < trials; ++i)
      expected.insert(static_cast<int>(i));
    EXPECT_EQ(indices, expected);
  }

  // The index of the first event of `kind` whose message has `text`, from `from` on; -1: none.
  static int find_event(const json& results, const std::string& kind, const std::string& text,
                        int from = 0) {
    const json& events = results["events"];
    for (int i = from; i < static_cast<int>(events.size()); ++i) {
      if (events[i]["kind"] == kind &&
          events[i]["message"].get<std::string>().find(text) != std::string::npos) {
        return i;
      }
    }
    return -1;
  }

  double time_scale_;
  fs::path dir_;
  std::map<std::string, std::string> ports_;
  std::unique_ptr<test_process::Child> devsim_;
  std::unique_ptr<test_process::Child> benchd_;
  bench::daemon::DaemonAddress address_;
};

}  // namespace daemon_test
