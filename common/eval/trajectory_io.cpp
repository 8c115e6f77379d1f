#include "common/eval/trajectory_io.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string_view>
#include <vector>

namespace omnislam::eval {
namespace {

constexpr double kMaxQuaternionNormError = 1e-2;  // |‖q‖ - 1| accepted (then normalised)
constexpr double kMaxRotationError = 1e-3;        // ‖RᵀR - I‖ accepted

/// Splits on spaces, tabs and commas; empty fields vanish.
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',')) ++i;
    std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != ',') ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

std::string where(const std::string& path, std::size_t line) {
  return path + ":" + std::to_string(line);
}

Result<double> parse_number(std::string_view field, const std::string& at, std::size_t column) {
  double value = 0.0;
  const char* begin = field.data();
  if (!field.empty() && field.front() == '+') ++begin;
  auto [end, ec] = std::from_chars(begin, field.data() + field.size(), value);
  if (ec != std::errc() || end != field.data() + field.size())
    return fail(at + ": column " + std::to_string(column) + ": '" + std::string(field) +
                "' is not a number");
  if (!std::isfinite(value))
    return fail(at + ": column " + std::to_string(column) + ": '" + std::string(field) +
                "' is not a finite number");
  return value;
}

/// Seconds as written ("1305031102.160407", "1.037359e-01") to ns. Plain
/// decimals are converted digit by digit, so no precision is lost.
Result<TimeNs> parse_seconds(std::string_view field, const std::string& at, std::size_t column) {
  std::string_view s = field;
  bool negative = false;
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  const std::size_t dot = s.find('.');
  const std::string_view int_part = s.substr(0, dot);
  const std::string_view frac_part = dot == std::string_view::npos ? "" : s.substr(dot + 1);
  auto all_digits = [](std::string_view v) {
    for (char c : v) if (c < '0' || c > '9') return false;
    return true;
  };
  if (!int_part.empty() && int_part.size() <= 10 && all_digits(int_part) && all_digits(frac_part)) {
    TimeNs ns = 0;
    for (char c : int_part) ns = ns * 10 + (c - '0');
    if (ns > 9'000'000'000)
      return fail(at + ": column " + std::to_string(column) + ": time stamp out of range");
    ns *= 1'000'000'000;
    TimeNs frac = 0;
    for (std::size_t k = 0; k < 9; ++k) frac = frac * 10 + (k < frac_part.size() ? frac_part[k] - '0' : 0);
    if (frac_part.size() > 9 && frac_part[9] >= '5') ++frac;  // round half up
    ns += frac;
    return negative ? -ns : ns;
  }
  auto seconds = parse_number(field, at, column);
  if (!seconds) return seconds.error();
  if (std::abs(*seconds) > 9.2e9) return fail(at + ": column " + std::to_string(column) + ": time stamp out of range");
  return s_to_ns(*seconds);
}

/// Integer nanoseconds ("1403636579763555584"); falls back to a float value.
Result<TimeNs> parse_nanoseconds(std::string_view field, const std::string& at, std::size_t column) {
  TimeNs ns = 0;
  auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), ns);
  if (ec == std::errc() && end == field.data() + field.size()) return ns;
  auto value = parse_number(field, at, column);
  if (!value) return value.error();
  if (std::abs(*value) > 9.2e18) return fail(at + ": column " + std::to_string(column) + ": time stamp out of range");
  return static_cast<TimeNs>(std::llround(*value));
}

/// Calls `on_line(fields, "file:line")` for every data line (not blank, not
/// starting with '#'). Stops at the first error.
Status for_each_data_line(
    const std::string& path,
    const std::function<Status(const std::vector<std::string_view>&, const std::string&)>& on_line) {
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open file");
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string_view view(line);
    if (number == 1 && view.substr(0, 3) == "\xEF\xBB\xBF") view.remove_prefix(3);  // UTF-8 BOM
    const std::size_t first = view.find_first_not_of(" \t");
    if (first == std::string_view::npos || view[first] == '#') continue;
    Status status = on_line(split_fields(view), where(path, number));
    if (!status) return status;
  }
  if (in.bad()) return fail(path + ": read error");
  return ok_status();
}

Status expect_columns(const std::vector<std::string_view>& fields, std::size_t expected,
                      bool at_least, const std::string& at, const char* layout) {
  const bool good = at_least ? fields.size() >= expected : fields.size() == expected;
  if (good) return ok_status();
  return fail(at + ": expected " + std::string(at_least ? "at least " : "") +
              std::to_string(expected) + " numbers (" + layout + "), got " +
              std::to_string(fields.size()));
}

Result<Eigen::Quaterniond> unit_quaternion(double w, double x, double y, double z, const std::string& at) {
  Eigen::Quaterniond q(w, x, y, z);
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > kMaxQuaternionNormError)
    return fail(at + ": quaternion norm is " + std::to_string(norm) + ", expected 1");
  q.normalize();
  return q;
}

/// Checks that every stamp is after the one before (catches unsorted and
/// duplicate stamps; duplicates are dropped instead when allowed) and that
/// there is at least one pose.
Result<Trajectory> finish(Trajectory trajectory, const std::vector<std::string>& line_of,
                          const ReadOptions& options) {
  if (trajectory.empty()) return fail(trajectory.source + ": no poses (empty file or only comments)");
  if (!trajectory.has_stamps) return trajectory;
  std::vector<StampedPose> kept{trajectory.poses.front()};
  std::size_t previous_line = 0;
  for (std::size_t k = 1; k < trajectory.size(); ++k) {
    const TimeNs previous = kept.back().stamp;
    const TimeNs current = trajectory.poses[k].stamp;
    if (current == previous && options.allow_duplicate_stamps) {
      ++trajectory.dropped_duplicates;
      continue;
    }
    if (current <= previous) {
      return fail(line_of[k] + ": time stamp " + std::to_string(ns_to_s(current)) + " s is " +
                  (current == previous ? "a duplicate of" : "before") + " the previous one (" +
                  line_of[previous_line] + "); stamps must be strictly increasing" +
                  (current == previous ? " (--allow-duplicate-stamps keeps the first pose of each stamp)" : ""));
    }
    kept.push_back(trajectory.poses[k]);
    previous_line = k;
  }
  trajectory.poses = std::move(kept);
  return trajectory;
}

Result<std::vector<double>> numbers(const std::vector<std::string_view>& fields, std::size_t first,
                                    std::size_t count, const std::string& at) {
  std::vector<double> values(count);
  for (std::size_t k = 0; k < count; ++k) {
    auto value = parse_number(fields[first + k], at, first + k + 1);
    if (!value) return value.error();
    values[k] = *value;
  }
  return values;
}

/// Line layout of the "stamp, position, quaternion" formats (TUM, EuRoC).
struct PoseLineLayout {
  std::size_t columns;
  bool at_least;  ///< more columns allowed (EuRoC: velocities, biases)
  const char* description;
  Result<TimeNs> (*parse_stamp)(std::string_view, const std::string&, std::size_t);
  bool w_first;  ///< quaternion w x y z (EuRoC) instead of x y z w (TUM)
};

Result<Trajectory> read_position_quaternion(const std::string& path, const PoseLineLayout& layout,
                                            const ReadOptions& options) {
  Trajectory trajectory{path, true, {}};
  std::vector<std::string> line_of;
  Status status = for_each_data_line(path, [&](const auto& fields, const std::string& at) -> Status {
    if (Status s = expect_columns(fields, layout.columns, layout.at_least, at, layout.description); !s) return s;
    auto stamp = layout.parse_stamp(fields[0], at, 1);
    if (!stamp) return stamp.error();
    auto v = numbers(fields, 1, 7, at);
    if (!v) return v.error();
    const auto& n = *v;
    auto q = layout.w_first ? unit_quaternion(n[3], n[4], n[5], n[6], at) : unit_quaternion(n[6], n[3], n[4], n[5], at);
    if (!q) return q.error();
    StampedPose pose;
    pose.stamp = *stamp;
    pose.T_world_body.linear() = q->toRotationMatrix();
    pose.T_world_body.translation() = Eigen::Vector3d(n[0], n[1], n[2]);
    trajectory.poses.push_back(pose);
    line_of.push_back(at);
    return ok_status();
  });
  if (!status) return status.error();
  return finish(std::move(trajectory), line_of, options);
}

}  // namespace

const char* to_string(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::tum: return "tum";
    case TrajectoryFormat::kitti: return "kitti";
    case TrajectoryFormat::euroc: return "euroc";
    case TrajectoryFormat::mcap: return "mcap";
  }
  return "?";
}

Result<TrajectoryFormat> parse_format(const std::string& name) {
  for (auto format : {TrajectoryFormat::tum, TrajectoryFormat::kitti, TrajectoryFormat::euroc,
                      TrajectoryFormat::mcap}) {
    if (name == to_string(format)) return format;
  }
  return fail("unknown trajectory format '" + name + "' (expected tum, kitti, euroc or mcap)");
}

Result<TrajectoryFormat> detect_format(const std::string& path) {
  auto ends_with = [&](std::string_view suffix) {
    return path.size() >= suffix.size() &&
           std::string_view(path).substr(path.size() - suffix.size()) == suffix;
  };
  if (ends_with(".mcap")) return TrajectoryFormat::mcap;
  if (ends_with(".csv")) return TrajectoryFormat::euroc;
  // Reading the first line of a pipe consumes it: the reader would then miss
  // the first poses. Only a regular file can be looked at first.
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    return fail(path + ": not a regular file (a pipe?): its format cannot be detected without consuming its "
                       "first poses; give it with --ref-format / --est-format");
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open file");
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::size_t columns = split_fields(line).size();
    if (line.find(',') != std::string::npos && columns >= 8) return TrajectoryFormat::euroc;
    if (columns == 12) return TrajectoryFormat::kitti;
    if (columns == 8) return TrajectoryFormat::tum;
    return fail(path + ": cannot tell the format from the first data line (" +
                std::to_string(columns) + " columns); give it with --ref-format / --est-format");
  }
  return fail(path + ": no poses (empty file or only comments)");
}

Result<Trajectory> read_tum(const std::string& path, const ReadOptions& options) {
  return read_position_quaternion(path, {8, false, "t tx ty tz qx qy qz qw", parse_seconds, false}, options);
}

Result<Trajectory> read_kitti(const std::string& path, const std::optional<std::string>& times_path,
                              const ReadOptions& options) {
  Trajectory trajectory{path, false, {}};
  std::vector<std::string> line_of;
  Status status = for_each_data_line(path, [&](const auto& fields, const std::string& at) -> Status {
    if (Status s = expect_columns(fields, 12, false, at, "row-major 3x4 [R|t]"); !s) return s;
    auto v = numbers(fields, 0, 12, at);
    if (!v) return v.error();
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = (*v)[4 * r + c];
      t(r) = (*v)[4 * r + 3];
    }
    const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
    if (orthogonality > kMaxRotationError || R.determinant() <= 0.0)
      return fail(at + ": the 3x3 part is not a rotation (|RᵀR - I| = " +
                  std::to_string(orthogonality) + ", det = " + std::to_string(R.determinant()) + ")");
    // Kept as written (like evo): inverses use Rᵀ, so a float-rounded file
    // gives the same relative poses as evo's.
    StampedPose pose;
    pose.T_world_body.linear() = R;
    pose.T_world_body.translation() = t;
    trajectory.poses.push_back(pose);
    line_of.push_back(at);
    return ok_status();
  });
  if (!status) return status.error();
  if (times_path) {
    std::size_t k = 0;
    Status times = for_each_data_line(*times_path, [&](const auto& fields, const std::string& at) -> Status {
      if (fields.size() != 1) return fail(at + ": expected 1 number (time in s), got " + std::to_string(fields.size()));
      auto stamp = parse_seconds(fields[0], at, 1);
      if (!stamp) return stamp.error();
      if (k >= trajectory.size())
        return fail(at + ": more times than poses in " + path + " (" + std::to_string(trajectory.size()) + ")");
      trajectory.poses[k].stamp = *stamp;
      line_of[k] = at;  // stamp errors point at the times file
      ++k;
      return ok_status();
    });
    if (!times) return times.error();
    if (k != trajectory.size())
      return fail(*times_path + ": " + std::to_string(k) + " times for " +
                  std::to_string(trajectory.size()) + " poses in " + path);
    trajectory.has_stamps = true;
  }
  return finish(std::move(trajectory), line_of, options);
}

Result<Trajectory> read_euroc(const std::string& path, const ReadOptions& options) {
  return read_position_quaternion(path, {8, true, "t[ns], px, py, pz, qw, qx, qy, qz", parse_nanoseconds, true},
                                  options);
}

namespace {
McapTrajectoryReader g_mcap_reader = nullptr;
}  // namespace

void set_mcap_trajectory_reader(McapTrajectoryReader reader) { g_mcap_reader = reader; }

Result<Trajectory> read_trajectory(const std::string& path, TrajectoryFormat format,
                                   const std::optional<std::string>& kitti_times, const ReadOptions& options) {
  switch (format) {
    case TrajectoryFormat::tum: return read_tum(path, options);
    case TrajectoryFormat::kitti: return read_kitti(path, kitti_times, options);
    case TrajectoryFormat::euroc: return read_euroc(path, options);
    case TrajectoryFormat::mcap:
      if (g_mcap_reader) return g_mcap_reader(path, options);
      return fail(path + ": this program cannot read MCAP recordings (it is built without the message "
                  "classes, omnislam::eval_mcap); convert to TUM");
  }
  return fail(path + ": unknown format");
}

Result<Trajectory> read_trajectory(const std::string& path) {
  auto f = detect_format(path);
  if (!f) return f.error();
  return read_trajectory(path, *f);
}

}  // namespace omnislam::eval
