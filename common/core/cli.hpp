// Command-line checks shared by every executable, so each kind of bad option
// value gets one message everywhere (docs/robustness.md):
//   cli::range(lo, hi), cli::at_least(lo), cli::above(lo)  numbers (NaN and
//       infinities refused: CLI::Range lets "nan" through, and its message
//       prints double max as a 300-digit number)
//   cli::add_log_level(app, level)   --log-level, one of the spdlog levels
//   cli::parse(app, argc, argv)      CLI11_PARSE, plus "did you mean --x?" for
//       a mistyped option
// CLI11 is header-only and heavy: include this only in main() files.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

namespace omnislam::cli {

namespace detail {

inline std::string number(double v) { return fmt::format("{}", v); }

/// The option's text as a finite number, or the message saying why not.
inline std::string parse_finite(const std::string& s, double& x) {
  const char* b = s.c_str();
  char* end = nullptr;
  x = std::strtod(b, &end);
  if (s.empty() || end == b || *end != '\0') return "expected a number, got '" + s + "'";
  if (!std::isfinite(x)) return "must be a finite number, got '" + s + "'";
  return {};
}

inline std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

inline void option_names(const CLI::App& app, std::vector<std::string>& out) {
  for (const CLI::Option* o : app.get_options()) {
    for (const auto& n : o->get_lnames()) out.push_back("--" + n);
    for (const auto& n : o->get_snames()) out.push_back("-" + n);
  }
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) option_names(*sub, out);
}

}  // namespace detail

/// The nearest option of `app` (and its option groups and subcommands) to a
/// mistyped `arg` ("--budgte=5" -> "--budget"), or "" when none is close.
inline std::string nearest_option(const CLI::App& app, std::string arg) {
  if (arg.size() < 2 || arg[0] != '-') return {};
  if (const auto eq = arg.find('='); eq != std::string::npos) arg.resize(eq);
  std::vector<std::string> names;
  detail::option_names(app, names);
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, arg.size() / 3) + 1;
  for (const auto& n : names) {
    const std::size_t d = detail::edit_distance(arg, n);
    if (d < best_d) best_d = d, best = n;
  }
  return best;
}

/// A number in [lo, hi] ("--budget: must be in [0, 100000], got -5").
inline CLI::Validator range(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double x = 0;
        if (auto e = detail::parse_finite(s, x); !e.empty()) return e;
        if (x < lo || x > hi) return "must be in [" + detail::number(lo) + ", " + detail::number(hi) + "], got " + s;
        return {};
      },
      "in [" + detail::number(lo) + ", " + detail::number(hi) + "]");
}

/// A finite number >= lo.
inline CLI::Validator at_least(double lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        double x = 0;
        if (auto e = detail::parse_finite(s, x); !e.empty()) return e;
        if (x < lo) return "must be >= " + detail::number(lo) + ", got " + s;
        return {};
      },
      ">= " + detail::number(lo));
}

/// A finite number > lo.
inline CLI::Validator above(double lo) {
  return CLI::Validator(
      [lo](std::string& s) -> std::string {
        double x = 0;
        if (auto e = detail::parse_finite(s, x); !e.empty()) return e;
        if (!(x > lo)) return "must be > " + detail::number(lo) + ", got " + s;
        return {};
      },
      "> " + detail::number(lo));
}

/// --log-level: one of spdlog's level names (an unknown name used to turn logging off).
inline CLI::Option* add_log_level(CLI::App& app, std::string& level) {
  return app.add_option("--log-level", level, "trace | debug | info | warn | error | off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
}

/// CLI11_PARSE as a function: the exit code when main() should return now
/// (--help, a bad option), nullopt to go on. An unknown option is named with
/// the nearest known one ("unknown option '--budgte' (did you mean --budget?)").
inline std::optional<int> parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ExtrasError& e) {
    const std::string name = std::filesystem::path(app.get_name()).filename().string();
    const auto rest = app.remaining(true);
    const bool any_option = std::any_of(rest.begin(), rest.end(), [](const std::string& a) {
      return a.size() > 1 && a[0] == '-';
    });
    for (const auto& arg : rest) {
      if (arg.size() < 2 || arg[0] != '-') {
        // "--budgte 5": the 5 is the mistyped option's value, not news.
        if (!any_option) std::cerr << name << ": unexpected argument '" << arg << "'\n";
        continue;
      }
      const std::string near = nearest_option(app, arg);
      std::cerr << name << ": unknown option '" << arg << "'"
                << (near.empty() ? std::string() : " (did you mean " + near + "?)") << "\n";
    }
    std::cerr << "Run with --help for more information.\n";
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
}

}  // namespace omnislam::cli
