// One logger for the whole project (spdlog), with the service name as prefix.
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace omnislam {

/// Sets the process-wide logger: messages read "[12:00:00.123] [tracker0] [info] ...".
/// `level` is one of trace, debug, info, warn, error, off. Call once in main().
void init_logging(const std::string& service_name, const std::string& level = "info");

/// The process-wide logger (a default "omnislam" one before init_logging).
spdlog::logger& log();

}  // namespace omnislam
