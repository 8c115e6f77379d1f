#include "common/core/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace omnislam {
namespace {
std::shared_ptr<spdlog::logger>& logger_slot() {
  static std::shared_ptr<spdlog::logger> logger = [] {
    auto l = spdlog::stderr_color_mt("omnislam");
    l->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
    return l;
  }();
  return logger;
}
}  // namespace

void init_logging(const std::string& service_name, const std::string& level) {
  auto l = std::make_shared<spdlog::logger>(
      service_name, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  l->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  // spdlog turns an unknown name into "off" (all logging silently gone); the
  // executables check --log-level (common/core/cli.hpp), this is the backstop.
  auto lv = spdlog::level::from_str(level);
  const bool unknown = lv == spdlog::level::off && level != "off";
  l->set_level(unknown ? spdlog::level::info : lv);
  logger_slot() = l;
  if (unknown) l->warn("log level '{}' is not one of trace, debug, info, warn, error, off; using info", level);
}

spdlog::logger& log() { return *logger_slot(); }

}  // namespace omnislam
