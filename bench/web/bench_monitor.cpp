#include "bench/web/bench_monitor.hpp"

#include <algorithm>
#include <cmath>

namespace bench::web {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;

// A status read waits this long: benchd answers it from a snapshot at once, so a longer wait
// means it is stopped or hung, which the page must show soon.
constexpr milliseconds status_timeout{3000};
// The queue is read this often [ms] (and whenever the state changes).
constexpr double queue_period_ms = 2000.0;
// The accelerometer plot keeps at most this many points of one window (a 300 s window read
// every 0.5 s has 600).
constexpr std::size_t window_points = 4000;

double wall_ms() {
  return static_cast<double>(
      std::chrono::duration_cast<milliseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
}

const json& at(const json& j, const char* key) {
  static const json none;
  return j.is_object() && j.contains(key) ? j[key] : none;
}

// The first point of `points` (in the order of their seq) that a page which has seen up to `seq`
// has not: each stream's update looks at its new points only.
template <class Points>
auto after(const Points& points, std::uint64_t seq) {
  return std::upper_bound(points.begin(), points.end(), seq,
                          [](std::uint64_t s, const auto& p) { return s < p.seq; });
}

// The trials of a campaign's results as the heading-error plot wants them.
json trials_of(const json& results) {
  json trials = json::array();
  for (const json& t : at(results, "trials")) {
    json errors = json::array();
    for (const json& a : at(t, "alignments")) {
      errors.push_back({{"compensation", at(a, "compensation")},
                        {"heading_error_deg", at(a, "heading_error_deg")}});
    }
    trials.push_back(
        {{"step", at(t, "step")},
         {"trial", at(t, "trial_index").is_number() ? at(t, "trial_index").get<int>() + 1 : 0},
         {"errors", errors}});
  }
  return {{"campaign_id", at(results, "campaign_id")},
          {"campaign", at(results, "campaign")},
          {"trials", trials}};
}

}  // namespace

std::string without_paths(std::string_view text) {
  // What ends a path in a sentence, and what may stand just before one.
  const auto ends = [](char ch) {
    return std::string_view(" \t\r\n'\"`:;,)]}").find(ch) != std::string_view::npos;
  };
  const auto opens = [](char ch) {
    return std::string_view(" \t\r\n'\"`(=[{,:").find(ch) != std::string_view::npos;
  };
  std::string out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (text[i] != '/' || (i > 0 && !opens(text[i - 1])) || i + 1 == text.size() ||
        ends(text[i + 1])) {
      out += text[i++];
      continue;
    }
    std::size_t end = i;
    while (end < text.size() && !ends(text[end]))
      ++end;
    const std::string_view path = text.substr(i, end - i);
    const std::string_view name = path.substr(path.find_last_of('/') + 1);
    out += name.empty() ? std::string_view("...") : name;
    i = end;
  }
  return out;
}

void without_paths(json& value) {
  if (value.is_string()) {
    value = without_paths(value.get<std::string>());
  } else if (value.is_structured()) {
    for (json& item : value)
      without_paths(item);
  }
}

BenchMonitor::BenchMonitor(BenchLink link, const WebConfig& config)
    : link_(std::move(link)),
      poll_period_(static_cast<std::int64_t>(config.poll_s * 1000.0)),
      // About 2000 points over the plot's span, and never more often than the polls.
      temperature_period_ms_(std::max(config.history_h * 3.6e6 / 2000.0, config.poll_s * 1000.0)),
      temperature_points_(
          static_cast<std::size_t>(config.history_h * 3.6e6 / temperature_period_ms_) + 1),
      history_ms_(config.history_h * 3.6e6),
      thread_([this] { run(); }) {}

BenchMonitor::~BenchMonitor() {
  stop();
  thread_.join();
}

void BenchMonitor::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
}

json BenchMonitor::call(const json& request, milliseconds timeout) const {
  return daemon::call_daemon(link_.daemon, request, timeout);
}

std::uint64_t BenchMonitor::version() const {
  const std::lock_guard lock(mutex_);
  return version_;
}

bool BenchMonitor::wait_for(std::uint64_t seen, milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return stopping_ || version_ > seen; }) &&
         !stopping_;
}

void BenchMonitor::run() {
  for (;;) {
    poll();
    std::unique_lock lock(mutex_);
    if (changed_.wait_for(lock, poll_period_, [this] { return stopping_; })) return;
  }
}

void BenchMonitor::poll() {
  const double now = wall_ms();
  json status;
  std::string why;
  try {
    status = call({{"call", "status"}}, status_timeout);
    if (!status.value("ok", false)) why = "benchd refused: " + status.value("error", std::string());
  } catch (const std::exception& e) {
    why = e.what();
  }
  why = without_paths(why);
  if (!why.empty()) {
    const std::lock_guard lock(mutex_);
    if (reachable_ || version_ == 0) unreachable_since_ms_ = now;
    reachable_ = false;
    unreachable_why_ = why;
    ++version_;
    changed_.notify_all();
    return;
  }
  status.erase("ok");
  without_paths(status);
  // The queue and the trials are read here, outside the lock: the pages never wait on the daemon.
  const std::string state = status.value("state", "");
  json queue;
  bool state_changed = false;
  {
    const std::lock_guard lock(mutex_);
    state_changed = status_.value("state", "") != state;
  }
  if (state_changed || now - last_queue_ms_ >= queue_period_ms) {
    try {
      const json list = call({{"call", "list"}}, status_timeout);
      if (list.value("ok", false)) queue = at(list, "queue");
      without_paths(queue);
      last_queue_ms_ = now;
    } catch (const std::exception&) {
      // Read again at the next poll; the status said the daemon answers.
    }
  }
  refresh_trials(status);
  const std::lock_guard lock(mutex_);
  reachable_ = true;
  unreachable_why_.clear();
  if (queue.is_array() && queue != queue_) {
    queue_ = std::move(queue);
    ++queue_version_;
  }
  take_status(std::move(status), now);
  ++version_;
  changed_.notify_all();
}

void BenchMonitor::refresh_trials(const json& status) {
  // Read again when a trial was committed or the state moved (the last trial of a campaign is
  // committed just before it ends).
  const json& campaign = at(status, "campaign_id");
  const std::string key = campaign.dump() + "/" + at(at(status, "progress"), "units_done").dump() +
                          "/" + status.value("state", "");
  if (key == trials_key_) return;
  std::int64_t id = campaign.is_number_integer() ? campaign.get<std::int64_t>() : 0;
  if (id == 0) {
    // Idle: the campaign that ran last, once more, for its last trial.
    const std::lock_guard lock(mutex_);
    const json& last = at(trials_, "campaign_id");
    id = last.is_number_integer() ? last.get<std::int64_t>() : 0;
  }
  if (id == 0) {
    trials_key_ = key;
    return;
  }
  try {
    const json results = call({{"call", "results"}, {"campaign_id", id}}, status_timeout);
    if (!results.value("ok", false)) return;
    json trials = trials_of(results);
    trials_key_ = key;
    const std::lock_guard lock(mutex_);
    if (trials != trials_) {
      trials_ = std::move(trials);
      ++trials_version_;
    }
  } catch (const std::exception&) {
    // Read again at the next poll.
  }
}

void BenchMonitor::take_status(json status, double now) {
  const json& devices = at(status, "devices");
  const json& chamber = at(devices, "chamber");
  const json& imu = at(status, "imu");
  const json air = at(chamber, "air_c");
  const json imu_temp = at(imu, "temp_c");
  // A point per period of wall time or of bench time, whichever passes first: the same on a
  // real bench, and a simulated one that runs faster than real time still draws its night.
  const json& bench_time = at(status, "bench_time_s");
  const double bench_s = bench_time.is_number() ? bench_time.get<double>() : 0.0;
  if ((air.is_number() || imu_temp.is_number()) &&
      (now - last_temperature_ms_ >= temperature_period_ms_ ||
       std::abs(bench_s - last_temperature_bench_s_) * 1000.0 >= temperature_period_ms_)) {
    temperatures_.push_back({++seq_, now, air, at(chamber, "set_point_c"), imu_temp});
    last_temperature_ms_ = now;
    last_temperature_bench_s_ = bench_s;
  }
  while (temperatures_.size() > temperature_points_ ||
         (!temperatures_.empty() && now - temperatures_.front().wall_ms > history_ms_)) {
    temperatures_.pop_front();
  }
  const json& window = at(status, "window");
  if (at(window, "recording").is_boolean() && at(window, "recording").get<bool>()) {
    const std::string key = at(status, "campaign_id").dump() + "/" +
                            at(at(status, "step"), "number").dump() + "/" +
                            at(at(status, "trial"), "number").dump();
    if (key != window_) {
      window_ = key;
      window_points_.clear();
    }
    const json& error = at(window, "accel_error_mg");
    if (error.is_array() && error.size() == 3) {
      window_points_.push_back({++seq_, bench_s, error});
      if (window_points_.size() > window_points) window_points_.pop_front();
    }
  }
  status_ = std::move(status);
}

json BenchMonitor::update(Cursor& cursor) const {
  const std::lock_guard lock(mutex_);
  json u = {
      {"bench", link_.name}, {"reachable", reachable_}, {"status", status_}, {"version", version_}};
  if (!reachable_) {
    u["unreachable_since_ms"] = unreachable_since_ms_;
    u["unreachable_why"] = unreachable_why_;
  }
  if (cursor.queue_version != queue_version_) {
    u["queue"] = queue_;
    cursor.queue_version = queue_version_;
  }
  if (cursor.trials_version != trials_version_) {
    u["trials"] = trials_;
    cursor.trials_version = trials_version_;
  }
  json temperatures = json::array();
  for (auto p = after(temperatures_, cursor.temperature_seq); p != temperatures_.end(); ++p) {
    temperatures.push_back({p->wall_ms, p->air_c, p->set_point_c, p->imu_c});
    cursor.temperature_seq = p->seq;
  }
  if (!temperatures.empty()) u["temperatures"] = std::move(temperatures);
  if (cursor.window != window_) {
    cursor.window = window_;
    cursor.window_seq = 0;
    u["window_started"] = window_;
  }
  json points = json::array();
  for (auto p = after(window_points_, cursor.window_seq); p != window_points_.end(); ++p) {
    points.push_back({p->bench_s, p->error_mg});
    cursor.window_seq = p->seq;
  }
  if (!points.empty()) u["window_points"] = std::move(points);
  return u;
}

}  // namespace bench::web
