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
  l->set_level(spdlog::level::from_str(level));
  logger_slot() = l;
}

spdlog::logger& log() { return *logger_slot(); }

}  // namespace omnislam
