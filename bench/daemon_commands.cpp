// `bench submit|list|status|pause|resume|abort|cancel|results`: the control API of a running
// benchd.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "bench/commands.hpp"
#include "bench/daemon/api_client.hpp"
#include "devices/text.hpp"
#include "procedures/campaign.hpp"
#include "procedures/plan.hpp"

namespace bench {
namespace {

using nlohmann::json;

struct ClientOptions {
  daemon::DaemonAddress address;
  bool json = false;
  std::string file;
  std::int64_t campaign_id = 0;
  std::int64_t queue_id = 0;
  bool watch = false;
};

std::string env_or(const char* name, const char* fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? value : fallback;
}

// The call's reply, or the daemon's refusal as the command's error.
json call(const ClientOptions& o, const json& request) {
  json reply = daemon::call_daemon(o.address, request);
  if (!reply.value("ok", false)) {
    throw std::runtime_error("benchd refused: " + reply.value("error", std::string("no reason")));
  }
  return reply;
}

// A field of the daemon's reply as the terminal shows it: foreign text (names, paths, messages)
// escaped, so that it cannot send the terminal an escape sequence or forge a line.
std::string text(const json& j) {
  return j.is_string() ? devices::printable(j.get<std::string>()) : j.is_null() ? "-" : j.dump();
}

std::string duration(const json& seconds) {
  return seconds.is_number() ? procedures::format_duration(seconds.get<double>()) : "--";
}

std::string fixed(const json& v, int decimals) {
  if (!v.is_number()) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v.get<double>());
  return buf;
}

// The status as a few lines for people.
std::string status_text(const json& s) {
  const std::string state = s.value("state", "idle");
  if (state == "stopped") {
    return "benchd: the campaign queue stopped: " + text(s["queue_stopped"]) +
           "\n  no campaign runs and submissions are refused until benchd is restarted\n";
  }
  if (state == "reporting") {
    return "campaign " + text(s["campaign"]) + " (id " + text(s["campaign_id"]) +
           "): " + text(s["outcome"]) + "; writing its report\n";
  }
  if (state == "idle" || state == "starting" || state == "error") {
    return "benchd: " + state + (s.contains("message") ? ": " + text(s["message"]) : "") + "\n";
  }
  const json& p = s["progress"];
  std::string out =
      "campaign " + text(s["campaign"]) + " (id " + text(s["campaign_id"]) + "): " + state + "\n";
  out += "  step " + text(s["step"]["number"]) + "/" + text(s["step"]["count"]) + " " +
         text(s["step"]["name"]) + " (" + text(s["step"]["kind"]) + "), trial " +
         text(s["trial"]["number"]) + "/" + text(s["trial"]["count"]) + "\n";
  out += "  " + text(p["units_done"]) + "/" + text(p["units_total"]) + " trials+records (" +
         fixed(p["fraction"].get<double>() * 100.0, 0) + " %), bench " + duration(p["bench_s"]) +
         ", wall " + duration(p["wall_s"]) + ", ETA " + duration(p["eta_s"]) + "\n";
  if (state != "running") {
    const json since = s["suspension"].value("since_utc", json());
    out += "  " + state + (since.is_string() ? " since " + text(since) : "") + ": " +
           text(s["suspension"]["cause"]) + "\n";
  }
  const json& d = s["devices"];
  std::string angles = "-";
  if (d["turntable"].contains("angles_deg")) {
    angles.clear();
    for (const json& a : d["turntable"]["angles_deg"])
      angles += (angles.empty() ? "" : " / ") + fixed(a, 3);
  }
  out += "  turntable " + text(d["turntable"]["state"]) + " at " + angles + " deg; chamber " +
         text(d["chamber"]["state"]) + ", air " + fixed(d["chamber"].value("air_c", json()), 2) +
         " C (set " + fixed(d["chamber"].value("set_point_c", json()), 1) + " C); power " +
         text(d["power"]["state"]) + "\n";
  const json& imu = s["imu"];
  out += "  IMU " + std::string(imu.value("powered", false) ? "on" : "off") + ", " +
         fixed(imu["temp_c"], 2) + " C, " + fixed(imu["frame_rate_hz"], 0) +
         " frames/s (bench time), lost " + text(imu["lost_samples"]) + ", CRC errors " +
         text(imu["crc_errors"]) + ", malformed " + text(imu["malformed_frames"]) + "\n";
  const json window = s.value("window", json::object());
  if (window.value("recording", false)) {
    std::string error;
    for (const json& a : window["accel_error_mg"])
      error += (error.empty() ? "" : " / ") + fixed(a, 3);
    out += "  recording a window; accelerometer error " + error + " mg\n";
  }
  return out;
}

void submit(const ClientOptions& o) {
  // The daemon gets the texts, read here with the caller's own rights (docs/daemon.md).
  const json r = call(o, daemon::submit_request(std::filesystem::absolute(o.file)));
  if (o.json) {
    std::cout << r.dump() << '\n';
  } else {
    std::cout << "queued " << text(r["campaign"]) << " as entry " << text(r["queue_id"]) << " ("
              << text(r["ahead"]) << " ahead of it)\n";
  }
}

void list(const ClientOptions& o) {
  const json r = call(o, {{"call", "list"}});
  if (o.json) {
    std::cout << r.dump() << '\n';
    return;
  }
  std::printf("%-5s %-9s %-9s %-9s %-24s %s\n", "ENTRY", "STATE", "CAMPAIGN", "OUTCOME", "NAME",
              "SUBMITTED (UTC)");
  for (const json& e : r["queue"]) {
    std::printf("%-5s %-9s %-9s %-9s %-24s %s%s\n", text(e["queue_id"]).c_str(),
                text(e["state"]).c_str(), text(e["campaign_id"]).c_str(),
                text(e.value("outcome", json())).c_str(), text(e["campaign"]).c_str(),
                text(e["submitted_utc"]).c_str(),
                e["message"].get<std::string>().empty() ? "" : ("  " + text(e["message"])).c_str());
  }
}

void status(const ClientOptions& o) {
  if (!o.watch) {
    const json r = call(o, {{"call", "status"}});
    std::cout << (o.json ? r.dump() + "\n" : status_text(r));
    return;
  }
  // A live display: redrawn in place on a terminal, a line per change otherwise; it ends when
  // the campaign it watched is over (Ctrl-C ends it any time).
  const bool tty = ::isatty(STDOUT_FILENO) == 1;
  bool seen_campaign = false;
  std::string last;
  for (;;) {
    const json r = call(o, {{"call", "status"}});
    const std::string state = r.value("state", "idle");
    const std::string shown = o.json ? r.dump() + "\n" : status_text(r);
    if (tty && !o.json) {
      std::cout << "\x1b[H\x1b[J" << shown << std::flush;
    } else if (shown != last) {
      std::cout << shown << std::flush;
    }
    last = shown;
    if (state == "running" || state == "paused" || state == "suspended") seen_campaign = true;
    if (seen_campaign && (state == "idle" || state == "error")) return;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

void request(const ClientOptions& o, const std::string& name) {
  const json r = call(o, {{"call", name}});
  std::cout << (o.json ? r.dump() : name + " requested") << '\n';
}

void cancel(const ClientOptions& o) {
  const json r = call(o, {{"call", "cancel"}, {"queue_id", o.queue_id}});
  std::cout << (o.json ? r.dump() : "cancelled entry " + text(r["cancelled"])) << '\n';
}

void results(const ClientOptions& o) {
  const json r = call(o, {{"call", "results"}, {"campaign_id", o.campaign_id}});
  if (o.json) {
    std::cout << r.dump() << '\n';
    return;
  }
  std::cout << "campaign " << text(r["campaign"]) << " (id " << text(r["campaign_id"])
            << "): " << text(r["state"])
            << (text(r["message"]).empty() ? "" : ": " + text(r["message"])) << "\n  "
            << duration(r["bench_duration_s"]) << " on the bench in "
            << duration(r["wall_duration_s"]) << "; " << r["trials"].size() << " trials, "
            << r["events"].size() << " events; report " << text(r["report"]) << '\n';
  for (const json& t : r["trials"]) {
    std::cout << "  " << text(t["step"]) << " #" << t["trial_index"].get<int>() + 1 << " "
              << text(t["outcome"]);
    for (const json& a : t["alignments"]) {
      std::cout << "  " << text(a["compensation"]) << " " << fixed(a["heading_error_deg"], 4)
                << " deg";
    }
    std::cout << '\n';
  }
}

CLI::App* client_command(CLI::App& app, const std::string& name, const std::string& help,
                         const std::shared_ptr<ClientOptions>& o) {
  CLI::App* cmd = app.add_subcommand(name, help);
  cmd->add_option("--socket", o->address.socket,
                  "The daemon's Unix socket (default: $BENCH_SOCKET or /run/bench/benchd.sock)")
      ->capture_default_str();
  cmd->add_option("--tcp", o->address.tcp, "HOST:PORT of the daemon's TCP listener instead");
  cmd->add_option("--token", o->address.token, "The TCP listener's token (default: $BENCH_TOKEN)");
  cmd->add_flag("--json", o->json, "The daemon's reply as JSON");
  return cmd;
}

}  // namespace

void add_daemon_commands(CLI::App& app) {
  const auto make = [] {
    auto o = std::make_shared<ClientOptions>();
    o->address.socket = env_or("BENCH_SOCKET", "/run/bench/benchd.sock");
    o->address.token = env_or("BENCH_TOKEN", "");
    return o;
  };
  {
    auto o = make();
    CLI::App* cmd = client_command(
        app, "submit",
        "Queue a campaign on the running benchd (validated against its bench at once)", o);
    cmd->add_option("file", o->file, "Campaign file")->required()->check(CLI::ExistingFile);
    cmd->callback([o] { submit(*o); });
  }
  {
    auto o = make();
    client_command(app, "list", "The daemon's queue: every submitted campaign and its outcome", o)
        ->callback([o] { list(*o); });
  }
  {
    auto o = make();
    CLI::App* cmd = client_command(
        app, "status",
        "What the daemon is running: step, trial, devices, temperatures, turntable angles, IMU "
        "frame rate and data quality, progress and ETA",
        o);
    cmd->add_flag("--watch", o->watch, "A live display until the campaign ends");
    cmd->callback([o] { status(*o); });
  }
  for (const auto& [name, help] :
       {std::pair<std::string, std::string>{"pause",
                                            "Pause the running campaign: the bench is "
                                            "made safe; the trial is repeated on resume"},
        {"resume", "Resume a paused campaign"},
        {"abort",
         "Abort the running campaign: the bench is made safe, the campaign ends "
         "aborted"}}) {
    auto o = make();
    client_command(app, name, help, o)->callback([o, n = name] { request(*o, n); });
  }
  {
    auto o = make();
    CLI::App* cmd = client_command(
        app, "cancel",
        "Take a queued campaign out of the daemon's queue before it starts (abort stops a "
        "running one)",
        o);
    cmd->add_option("queue_id", o->queue_id, "Queue entry (bench list)")->required();
    cmd->callback([o] { cancel(*o); });
  }
  {
    auto o = make();
    CLI::App* cmd = client_command(
        app, "results", "A campaign's outcome, trials, events and report path, from the daemon", o);
    cmd->add_option("campaign_id", o->campaign_id, "Campaign id (bench list)")->required();
    cmd->callback([o] { results(*o); });
  }
}

}  // namespace bench
