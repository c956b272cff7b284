#include "bench/daemon/control_api.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <set>
#include <stdexcept>

#include <asio/post.hpp>
#include <spdlog/spdlog.h>

#include "bench/bench_setup.hpp"
#include "bench/campaign_session.hpp"
#include "devices/input_error.hpp"
#include "devices/text.hpp"
#include "procedures/campaign.hpp"
#include "procedures/plan.hpp"

namespace bench::daemon {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A request the API refuses: the reply's error text, and what the log says of it when the reply
// quotes the request (the log never holds a request's bytes: a client without the token must not
// be able to write into it).
class Refused : public std::runtime_error {
 public:
  explicit Refused(const std::string& why, const std::string& logged = "")
      : std::runtime_error(why), logged_(logged.empty() ? why : logged) {}
  const std::string& logged() const noexcept { return logged_; }

 private:
  std::string logged_;
};

// Refusals logged one by one in a window, and the window: a client sending bad requests in a
// loop must not flush the log's history (its files rotate), so the rest are only counted.
constexpr std::size_t refusals_logged_per_window = 10;
constexpr auto refusal_window = std::chrono::minutes(1);

// What the log says of a refusal that is no Refused (a campaign that does not validate, a store
// error): its message, which names a file by the path the client sent, escaped and cut short.
std::string logged_reason(const std::string& what) {
  constexpr std::size_t longest = 300;
  return devices::printable(what.substr(0, longest)) + (what.size() > longest ? "..." : "");
}

// Each call and the keys it takes besides "call" and "token".
const std::map<std::string, std::set<std::string>, std::less<>>& calls() {
  static const std::map<std::string, std::set<std::string>, std::less<>> known{
      {"submit", {"file", "files", "dry_run"}},
      {"cancel", {"queue_id"}},
      {"list", {}},
      {"status", {}},
      {"pause", {}},
      {"resume", {}},
      {"abort", {}},
      {"results", {"campaign_id"}}};
  return known;
}

std::string known_calls() {
  std::string names;
  for (const auto& [name, keys] : calls())
    names += (names.empty() ? "" : ", ") + name;
  return names;
}

// The call a request names, checked with the keys it takes. \throws Refused
std::string call_of(const json& request) {
  const auto call = request.find("call");
  if (call == request.end() || !call->is_string()) {
    throw Refused("the request has no \"call\" (known: " + known_calls() + ")");
  }
  std::string name = call->get<std::string>();
  const auto entry = calls().find(name);
  if (entry == calls().end()) {
    throw Refused("unknown call '" + name + "' (known: " + known_calls() + ")", "unknown call");
  }
  for (const auto& [key, value] : request.items()) {
    if (key != "call" && key != "token" && entry->second.count(key) == 0) {
      std::string why = "call '" + name + "' takes no key '";
      why += key;
      why += '\'';
      throw Refused(why, "call '" + name + "' with a key it does not take");
    }
  }
  return name;
}

// Text stored before it was checked may still hold invalid UTF-8: replaced (U+FFFD) rather than
// thrown, since a throw while replying would end the daemon.
std::string dump(const json& value) {
  return value.dump(-1, ' ', false, json::error_handler_t::replace);
}

// The campaign file a submission names. \throws Refused
fs::path submitted_file(const json& request) {
  const auto file = request.find("file");
  if (file == request.end() || !file->is_string()) {
    throw Refused("submit needs \"file\": the campaign file's absolute path");
  }
  const std::string name = file->get<std::string>();
  // A "\u0000" would cut the path short where the system reads it: another file.
  if (const auto fault = devices::find_text_fault(name)) {
    // Named as JSON, where the NUL shows as \u0000.
    throw Refused("submit: \"file\" " + dump(json(name)) + " holds " + fault->what +
                      " at byte offset " + std::to_string(fault->offset),
                  "submit: \"file\" holds " + fault->what);
  }
  fs::path path = name;
  if (!path.is_absolute()) throw Refused("submit: \"file\" must be an absolute path");
  return path;
}

// The texts a submission sends: the caller reads them itself, so the daemon never opens a file
// for a caller who might not be allowed to read it (docs/daemon.md, "Submitting").
// \throws Refused
procedures::SourceTexts submitted_texts(const json& request) {
  const auto files = request.find("files");
  if (files == request.end() || !files->is_object()) {
    throw Refused(
        "submit needs \"files\": the texts of the campaign file and of every file it names, by "
        "path (bench submit sends them)");
  }
  procedures::SourceTexts texts;
  for (const auto& [name, text] : files->items()) {
    if (!text.is_string()) throw Refused("submit: \"files\" holds texts (strings) only");
    texts.emplace(name, text.get<std::string>());
  }
  return texts;
}

// Whether a submission asks for its plan only ("dry_run": true). \throws Refused
bool submitted_dry_run(const json& request) {
  const auto dry_run = request.find("dry_run");
  if (dry_run == request.end()) return false;
  if (!dry_run->is_boolean()) throw Refused("submit: \"dry_run\" is true or false");
  return dry_run->get<bool>();
}

json alignment_json(const procedures::AlignmentRecord& a) {
  return {{"compensation", procedures::to_string(a.compensation)},
          {"outcome", procedures::to_string(a.outcome)},
          {"message", a.message},
          {"heading_deg", json_number(a.heading_deg)},
          {"heading_error_deg", json_number(a.heading_error_deg)},
          {"pitch_error_deg", json_number(a.pitch_error_deg)},
          {"roll_error_deg", json_number(a.roll_error_deg)},
          {"heading_sigma_deg", json_number(a.heading_sigma_deg)}};
}

json trial_json(const procedures::TrialRecord& t) {
  json alignments = json::array();
  for (const procedures::AlignmentRecord& a : t.alignments)
    alignments.push_back(alignment_json(a));
  return {{"step_index", t.step_index},
          {"step", t.step_name},
          {"trial_index", t.trial_index},
          {"start", procedures::to_string(t.start)},
          {"outcome", procedures::to_string(t.outcome)},
          {"message", t.message},
          {"truth_heading_deg", json_number(t.truth_heading_deg)},
          {"samples", t.samples},
          {"lost_samples", t.lost_samples},
          {"crc_errors", t.crc_errors},
          {"recording", t.recording},
          {"alignments", alignments}};
}

}  // namespace

bool same_token(std::string_view a, std::string_view b) noexcept {
  if (a.size() != b.size()) return false;
  unsigned diff = 0U;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |=
        static_cast<unsigned>(static_cast<unsigned char>(a[i]) ^ static_cast<unsigned char>(b[i]));
  }
  return diff == 0U;
}

ControlApi::ControlApi(asio::io_context& io, const DaemonConfig& config,
                       const devices::config::BenchConfig& bench, CampaignWorker& worker)
    : io_(io),
      config_(config),
      bench_(bench_setup(bench)),
      worker_(worker),
      store_(config.data_dir / "bench.sqlite") {}

ControlApi::~ControlApi() {
  validator_.join();
}

void ControlApi::handle(std::string_view request, bool over_tcp, Reply reply) {
  if (request.size() > config_.max_request_bytes) {
    reply(too_long(request.size(), over_tcp));
    return;
  }
  json answered;
  try {
    // Checked before parsing, so no error message quotes the bad bytes back.
    if (const auto fault = devices::find_text_fault(request)) {
      throw Refused("the request holds " + fault->what + " at byte offset " +
                    std::to_string(fault->offset) + ": a request is one line of UTF-8 JSON");
    }
    json parsed;
    try {
      parsed = json::parse(request);
    } catch (const json::parse_error& e) {
      throw Refused(std::string("the request is not JSON: ") + e.what(), "not JSON");
    }
    if (!parsed.is_object()) throw Refused("the request must be a JSON object");
    // Over TCP (which always has a token), every request carries it.
    if (over_tcp) {
      const auto token = parsed.find("token");
      if (token == parsed.end() || !token->is_string() || !config_.tcp ||
          !same_token(token->get<std::string>(), config_.tcp->token)) {
        throw Refused("refused: a request over TCP needs the daemon's token");
      }
    }
    const std::string call = call_of(parsed);
    if (call == "submit") {
      const fs::path file = submitted_file(parsed);
      const bool dry_run = submitted_dry_run(parsed);
      // A dry run queues nothing: it answers on a stopped queue too (its store still read).
      if (const std::string why = worker_.stopped(); !why.empty() && !dry_run) {
        throw Refused("the campaign queue stopped, so nothing submitted would run: " + why +
                      "; restart benchd once its store can be written");
      }
      // Checked before `reply` is handed on: a refusal here still has it to go to.
      procedures::SourceTexts texts = submitted_texts(parsed);
      // What the plan's calibrations depend on, read here: the store is the event loop's.
      std::optional<std::set<procedures::CoefficientKind>> stored;
      if (dry_run) stored = stored_kinds(store_, bench_.imu.serial);
      submit(file, std::move(texts), std::move(stored), request.size(), over_tcp, std::move(reply));
      return;
    }
    answered = answer(call, parsed);
    answered["ok"] = true;
  } catch (const Refused& e) {
    answered = {{"ok", false}, {"error", e.what()}};
    log_refusal(request.size(), over_tcp, e.logged());
  } catch (const std::exception& e) {
    // An input error (a campaign file) or a store error: named, and nothing was changed.
    answered = {{"ok", false}, {"error", e.what()}};
    log_refusal(request.size(), over_tcp, logged_reason(e.what()));
  }
  reply(dump(answered));
}

std::string ControlApi::too_long(std::size_t bytes, bool over_tcp) {
  log_refusal(bytes, over_tcp, "longer than max_request_bytes");
  return error_reply("the request is longer than " + std::to_string(config_.max_request_bytes) +
                     " bytes");
}

void ControlApi::log_refusal(std::size_t bytes, bool over_tcp, const std::string& reason) {
  const auto now = std::chrono::steady_clock::now();
  if (now - refusal_window_start_ >= refusal_window) {
    if (refusals_unlogged_ > 0) {
      spdlog::warn("{} more API requests were refused in the minute before (not logged one by one)",
                   refusals_unlogged_);
    }
    refusal_window_start_ = now;
    refusals_logged_ = 0;
    refusals_unlogged_ = 0;
  }
  if (refusals_logged_ == refusals_logged_per_window) {
    ++refusals_unlogged_;
    return;
  }
  ++refusals_logged_;
  // Its size and why, never its bytes.
  spdlog::warn("API request refused ({} bytes over {}): {}{}", bytes,
               over_tcp ? "TCP" : "the Unix socket", reason,
               refusals_logged_ == refusals_logged_per_window
                   ? "; further refusals this minute are counted, not logged"
                   : "");
}

std::string ControlApi::error_reply(const std::string& why) {
  return dump(json{{"ok", false}, {"error", why}});
}

json ControlApi::answer(const std::string& call, const json& request) {
  if (call == "list") return list();
  if (call == "results") return results(request);
  if (call == "cancel") return cancel(request);
  if (call == "status") return worker_.status();
  const bool done = call == "pause"    ? worker_.pause()
                    : call == "resume" ? worker_.resume()
                                       : worker_.abort();
  if (!done) {
    throw Refused(call == "resume" ? "nothing is paused" : "no campaign is running");
  }
  spdlog::info("{} requested through the API", call);
  return {{"requested", call}};
}

void ControlApi::submit(const fs::path& path, procedures::SourceTexts texts,
                        std::optional<std::set<procedures::CoefficientKind>> dry_run,
                        std::size_t bytes, bool over_tcp, Reply reply) {
  // Validated now against the daemon's bench, so a bad file is refused at once, not at night;
  // on the validator's thread, while the event loop answers the other calls. The plan's bounds
  // (procedures::max_campaign_units) keep even a hostile file's validation short.
  asio::post(validator_, [this, path, texts = std::move(texts), dry_run = std::move(dry_run), bytes,
                          over_tcp, reply = std::move(reply)]() mutable {
    std::string name;
    std::string text;
    json plan;
    std::string error;
    try {
      const procedures::Campaign campaign = procedures::load_campaign(path, bench_, texts);
      name = campaign.name;
      if (dry_run) {
        // As `bench run --dry-run` plans it: the calibrations the daemon's store (or the
        // campaign's coefficients file) does not provide go first.
        plan =
            plan_json(procedures::make_plan(with_calibrations(bench_, campaign, *dry_run), bench_));
      } else {
        text = procedures::texts_json(campaign.files);
      }
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = path.string() + ": the campaign could not be read";
    }
    // The store is the event loop's: the entry is written there.
    asio::post(io_, [this, path, name = std::move(name), text = std::move(text),
                     plan = std::move(plan), planned = dry_run.has_value(),
                     error = std::move(error), bytes, over_tcp, reply = std::move(reply)] {
      json answered;
      try {
        if (!error.empty()) throw std::runtime_error(error);
        answered =
            planned ? json{{"campaign", name}, {"plan", plan}} : enqueue(path.string(), name, text);
        answered["ok"] = true;
      } catch (const std::exception& e) {
        answered = {{"ok", false}, {"error", e.what()}};
        log_refusal(bytes, over_tcp, logged_reason(e.what()));
      }
      reply(dump(answered));
    });
  });
}

json ControlApi::enqueue(const std::string& file, const std::string& name,
                         const std::string& text) {
  const std::size_t ahead = queue_.waiting();
  const std::int64_t id = queue_.enqueue(file, text, name);
  worker_.wake();
  spdlog::info("queued {} from {} as entry {}", devices::printable(name), devices::printable(file),
               id);
  return {{"queue_id", id}, {"campaign", name}, {"ahead", ahead}};
}

json ControlApi::list() const {
  json entries = json::array();
  // The entries without their texts, their campaigns' outcomes joined in: one query.
  for (const QueueListing& l : queue_.listing()) {
    const QueueEntry& e = l.entry;
    json entry = {{"queue_id", e.id},
                  {"campaign", e.name},
                  {"file", e.file},
                  {"submitted_utc", e.submitted_utc},
                  {"state", procedures::to_string(e.state)},
                  {"campaign_id", e.campaign_id == 0 ? json(nullptr) : json(e.campaign_id)},
                  {"message", e.message}};
    if (l.outcome) {
      entry["outcome"] = procedures::to_string(*l.outcome);
      entry["bench_duration_s"] = l.bench_duration_s;
      entry["wall_duration_s"] = l.wall_duration_s;
    }
    entries.push_back(entry);
  }
  return {{"queue", entries}};
}

json ControlApi::cancel(const json& request) {
  const auto id = request.find("queue_id");
  if (id == request.end() || !id->is_number_integer()) {
    throw Refused("cancel needs \"queue_id\": an integer (bench list)");
  }
  const std::int64_t queue_id = id->get<std::int64_t>();
  // Conditional in the store, as the worker's start is: an entry is cancelled or started, never
  // both (Queue::take).
  if (queue_.take(queue_id, QueueState::queued, QueueState::finished, 0,
                  "cancelled through the API")) {
    spdlog::info("queue entry {} cancelled through the API", queue_id);
    worker_.wake();  // an entry waiting for its bench stops waiting
    return {{"cancelled", queue_id}};
  }
  const std::optional<QueueEntry> e = queue_.entry(queue_id);
  if (!e) throw Refused("no queue entry " + id->dump());
  if (e->state == QueueState::running) {
    throw Refused("entry " + id->dump() + " is running: abort stops it");
  }
  if (e->state == QueueState::reporting) {
    throw Refused("entry " + id->dump() + " has ended; its report is being written");
  }
  throw Refused("entry " + id->dump() + " has finished already");
}

json ControlApi::results(const json& request) const {
  const auto id = request.find("campaign_id");
  if (id == request.end() || !id->is_number_integer()) {
    throw Refused("results needs \"campaign_id\": an integer");
  }
  const auto campaign = store_.campaign(id->get<std::int64_t>());
  if (!campaign) throw Refused("no campaign " + id->dump() + " in the store");
  json trials = json::array();
  for (const procedures::TrialRecord& t : store_.trials(campaign->id))
    trials.push_back(trial_json(t));
  json events = json::array();
  for (const procedures::EventRecord& e : store_.events(campaign->id)) {
    events.push_back({{"wall_utc", e.wall_utc},
                      {"bench_time_s", json_number(e.bench_time_s)},
                      {"kind", e.kind},
                      {"message", e.message}});
  }
  const fs::path report =
      config_.data_dir / "reports" / ("c" + std::to_string(campaign->id)) / "report.html";
  return {{"campaign_id", campaign->id},
          {"campaign", campaign->name},
          {"state", procedures::to_string(campaign->state)},
          {"message", campaign->message},
          // null: not recorded (a store written before schema version 6), as in report.json
          {"software_version",
           campaign->software_version.empty() ? json(nullptr) : json(campaign->software_version)},
          {"bench_duration_s", campaign->bench_duration_s},
          {"wall_duration_s", campaign->wall_duration_s},
          {"report", fs::exists(report) ? json(report.string()) : json(nullptr)},
          {"trials", trials},
          {"events", events}};
}

}  // namespace bench::daemon
