#include "services/pose_optimiser/resume_state.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <fmt/format.h>

namespace omnislam::optimiser {

namespace {

constexpr const char* kHeader = "omnislam-pose-optimiser-state 1";

std::string pose_text(const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.rotation());
  const Eigen::Vector3d t = T.translation();
  return fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}", t.x(), t.y(), t.z(), q.w(), q.x(),
                     q.y(), q.z());
}

/// One line "key values...": reads the values with >>, fails naming the key.
class LineReader {
 public:
  LineReader(std::istream& in, std::string path) : in_(in), path_(std::move(path)) {}

  /// The next line, which must start with `key`; its values in *values.
  Status next(const std::string& key, std::istringstream* values) {
    std::string line;
    ++line_;
    if (!std::getline(in_, line)) return fail(fmt::format("{}: line {}: missing key '{}' (file cut?)", path_, line_, key));
    std::istringstream l(line);
    std::string k;
    l >> k;
    if (k != key) return fail(fmt::format("{}: line {}: expected key '{}', found '{}'", path_, line_, key, k));
    values->str(line.substr(line.find(key) + key.size()));
    values->clear();
    return {};
  }
  template <class T>
  Status read(std::istringstream& v, const std::string& key, T* out) {
    if (!(v >> *out)) return fail(fmt::format("{}: line {}: '{}': expected a number", path_, line_, key));
    if constexpr (std::is_floating_point_v<T>)
      if (!std::isfinite(*out)) return fail(fmt::format("{}: line {}: '{}': not a finite number", path_, line_, key));
    return {};
  }
  Status read_pose(std::istringstream& v, const std::string& key, Eigen::Isometry3d* T) {
    double x[7];
    for (double& e : x)
      if (auto s = read(v, key, &e); !s) return s;
    const Eigen::Quaterniond q(x[3], x[4], x[5], x[6]);
    if (std::abs(q.norm() - 1.0) > 1e-6)
      return fail(fmt::format("{}: line {}: '{}': quaternion norm {:.9f} is not 1", path_, line_, key, q.norm()));
    *T = Eigen::Isometry3d::Identity();
    T->linear() = q.normalized().toRotationMatrix();
    T->translation() = Eigen::Vector3d(x[0], x[1], x[2]);
    return {};
  }
  Status done(std::istringstream& v, const std::string& key) {
    std::string extra;
    if (v >> extra) return fail(fmt::format("{}: line {}: '{}': unexpected '{}' after the values", path_, line_, key, extra));
    return {};
  }
  int line() const { return line_; }

 private:
  std::istream& in_;
  std::string path_;
  int line_ = 1;  // the header is line 1
};

}  // namespace

Status write_resume_state(const std::string& path, const ResumeState& s) {
  std::string text = std::string(kHeader) + "\n";
  if (s.session.empty() || s.session.find_first_of(" \t\r\n") != std::string::npos)
    return fail(fmt::format("{}: session '{}' must be non-empty without whitespace", path, s.session));
  text += fmt::format("written_unix_ns {}\nsession {}\nlast_stamp_ns {}\nlast_frame_seq {}\nstate {}\nmap_version {}\n"
                      "next_keyframe_id {}\nT_world_rig {}\nrecent_covariance",
                      s.written_unix_ns, s.session, s.last_stamp_ns, s.last_frame_seq, static_cast<int>(s.state), s.map_version,
                      s.next_keyframe_id, pose_text(s.T_world_rig));
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) text += fmt::format(" {:.17g}", s.recent_covariance(r, c));
  text += fmt::format("\nrecent {}", s.recent.size());
  for (const auto& [stamp_ns, T] : s.recent) text += fmt::format(" {} {}", stamp_ns, pose_text(T));
  text += "\n";
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return fail(fmt::format("{}: cannot write the state file: {}", tmp, std::strerror(errno)));
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int write_errno = errno;
  if (std::fclose(f) != 0 || !written) {
    std::remove(tmp.c_str());
    return fail(fmt::format("{}: cannot write the state file: {}", tmp, std::strerror(written ? errno : write_errno)));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    return fail(fmt::format("{}: cannot rename {} to it: {}", path, tmp, std::strerror(e)));
  }
  return {};
}

Result<ResumeState> read_resume_state(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail(fmt::format("{}: cannot open the state file: {}", path, std::strerror(errno)));
  std::string header;
  if (!std::getline(in, header) || header != kHeader)
    return fail(fmt::format("{}: line 1: not a pose optimiser state file (expected '{}')", path, kHeader));
  LineReader r(in, path);
  ResumeState s;
  std::istringstream v;
  int state = 0;
  // Each key: its line, its values, nothing after them.
#define OMNISLAM_READ_KEY(key, ...)                          \
  if (auto st = r.next(key, &v); !st) return st.error();     \
  if (auto st = (__VA_ARGS__); !st) return st.error();       \
  if (auto st = r.done(v, key); !st) return st.error();
  OMNISLAM_READ_KEY("written_unix_ns", r.read(v, "written_unix_ns", &s.written_unix_ns))
  OMNISLAM_READ_KEY("session", [&]() -> Status {
    if (!(v >> s.session)) return fail(fmt::format("{}: line {}: 'session': missing", path, r.line()));
    return {};
  }())
  OMNISLAM_READ_KEY("last_stamp_ns", r.read(v, "last_stamp_ns", &s.last_stamp_ns))
  OMNISLAM_READ_KEY("last_frame_seq", r.read(v, "last_frame_seq", &s.last_frame_seq))
  OMNISLAM_READ_KEY("state", r.read(v, "state", &state))
  OMNISLAM_READ_KEY("map_version", r.read(v, "map_version", &s.map_version))
  OMNISLAM_READ_KEY("next_keyframe_id", r.read(v, "next_keyframe_id", &s.next_keyframe_id))
  OMNISLAM_READ_KEY("T_world_rig", r.read_pose(v, "T_world_rig", &s.T_world_rig))
  OMNISLAM_READ_KEY("recent_covariance", [&]() -> Status {
    for (int i = 0; i < 36; ++i)
      if (auto st = r.read(v, "recent_covariance", &s.recent_covariance(i / 6, i % 6)); !st) return st;
    return {};
  }())
  OMNISLAM_READ_KEY("recent", [&]() -> Status {
    std::size_t n = 0;
    if (auto st = r.read(v, "recent", &n); !st) return st;
    if (n > 2) return fail(fmt::format("{}: line {}: 'recent': {} poses, at most 2", path, r.line(), n));
    for (std::size_t i = 0; i < n; ++i) {
      TimeNs stamp_ns = 0;
      Eigen::Isometry3d T;
      if (auto st = r.read(v, "recent", &stamp_ns); !st) return st;
      if (auto st = r.read_pose(v, "recent", &T); !st) return st;
      s.recent.emplace_back(stamp_ns, T);
    }
    return {};
  }())
#undef OMNISLAM_READ_KEY
  if (state < static_cast<int>(msg::TRACKING_INITIALISING) || state > static_cast<int>(msg::TRACKING_DEGRADED))
    return fail(fmt::format("{}: 'state': {} is not a TrackingState", path, state));
  s.state = static_cast<msg::TrackingState>(state);
  if (s.next_keyframe_id < 1) return fail(fmt::format("{}: 'next_keyframe_id': must be >= 1, got 0", path));
  if (s.recent.size() == 2 && s.recent[0].first >= s.recent[1].first)
    return fail(fmt::format("{}: 'recent': stamps {} and {} ns are not increasing", path, s.recent[0].first,
                            s.recent[1].first));
  if (!s.recent.empty() && s.recent.back().first > s.last_stamp_ns)
    return fail(fmt::format("{}: 'recent': stamp {} ns is after last_stamp_ns {} ns", path, s.recent.back().first,
                            s.last_stamp_ns));
  return s;
}

Status check_resume_start(const ResumeState& s, const std::string& session, TimeNs now_unix_ns, double max_age_s) {
  if (s.session != session) return fail(fmt::format("written by session '{}', this is '{}' (another run's)", s.session, session));
  const double age_s = ns_to_s(now_unix_ns - s.written_unix_ns);
  if (age_s > max_age_s)
    return fail(fmt::format("written {:.1f} s ago, more than {:.1f} s (an earlier run's)", age_s, max_age_s));
  if (age_s < -1.0) return fail(fmt::format("written {:.1f} s in the future (clock changed?)", -age_s));
  return {};
}

std::string parent_process_session() {
  const pid_t ppid = getppid();
  std::ifstream stat("/proc/" + std::to_string(ppid) + "/stat");
  std::string line;
  if (std::getline(stat, line)) {
    // pid (comm) state ppid ... : comm may hold spaces; field 22 is the start time.
    const auto close = line.rfind(')');
    if (close != std::string::npos) {
      std::istringstream rest(line.substr(close + 2));
      std::string field;
      for (int i = 3; i <= 22 && (rest >> field); ++i)
        if (i == 22) return fmt::format("ppid-{}-{}", ppid, field);
    }
  }
  return fmt::format("ppid-{}", ppid);
}

}  // namespace omnislam::optimiser
