#include "bench/daemon/daemon_log.hpp"

#include <atomic>
#include <memory>

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/rotating_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace bench::daemon {
namespace {

std::atomic<std::int64_t> campaign_id{0};
std::atomic<std::int64_t> step_number{0};
std::atomic<std::int64_t> trial_number{0};

std::string id(char letter, std::int64_t value) {
  return value > 0 ? letter + std::to_string(value) : std::string(1, letter) + "-";
}

// spdlog's %* flag: the ids of the line.
class IdsFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& /*msg*/, const std::tm& /*time*/,
              spdlog::memory_buf_t& dest) override {
    const std::string text = log_ids();
    dest.append(text.data(), text.data() + text.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<IdsFlag>();
  }
};

}  // namespace

void set_log_ids(std::int64_t campaign, std::int64_t step, std::int64_t trial) noexcept {
  campaign_id = campaign;
  step_number = step;
  trial_number = trial;
}

std::string log_ids() {
  return id('c', campaign_id) + ' ' + id('s', step_number) + ' ' + id('t', trial_number);
}

void start_logging(const LogConfig& config) {
  auto console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  auto file = std::make_shared<spdlog::sinks::rotating_file_sink_mt>(
      config.file.string(), config.max_bytes, config.files);
  auto logger = std::make_shared<spdlog::logger>("benchd", spdlog::sinks_init_list{console, file});
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<IdsFlag>('*').set_pattern("%Y-%m-%dT%H:%M:%S.%e %l [%*] %v");
  logger->set_formatter(std::move(formatter));
  // Every line reaches the file at once: a crash must not swallow the last ones.
  logger->flush_on(spdlog::level::trace);
  spdlog::set_default_logger(std::move(logger));
}

}  // namespace bench::daemon
