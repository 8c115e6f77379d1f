#include "fusion/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace omnislam::sim {
namespace {

Status check_common(double length_m, double speed_mps, const TrajectoryOptions& o) {
  if (!(length_m >= 10.0 && length_m <= 1e5)) {
    return fail(fmt::format("trajectory length: must be in [10, 100000] m, got {}", length_m));
  }
  if (!(speed_mps > 0.0 && speed_mps <= 100.0)) {
    return fail(fmt::format("trajectory speed: must be in (0, 100] m/s, got {}", speed_mps));
  }
  if (!(o.height_m > 0.05 && o.height_m < 100.0)) {
    return fail(fmt::format("trajectory height_m: must be in (0.05, 100) m, got {}", o.height_m));
  }
  if (!(o.wobble_deg >= 0.0 && o.wobble_deg <= 10.0)) {
    return fail(fmt::format("trajectory wobble_deg: must be in [0, 10], got {}", o.wobble_deg));
  }
  return ok_status();
}

// n points evenly spaced by arc length along a closed dense polyline.
std::vector<Eigen::Vector2d> resample_closed(const std::vector<Eigen::Vector2d>& dense, int n) {
  std::vector<double> s(dense.size() + 1, 0.0);
  for (std::size_t i = 0; i < dense.size(); ++i) {
    s[i + 1] = s[i] + (dense[(i + 1) % dense.size()] - dense[i]).norm();
  }
  const double total = s.back();
  std::vector<Eigen::Vector2d> out;
  std::size_t j = 0;
  for (int k = 0; k < n; ++k) {
    const double target = total * k / n;
    while (j + 1 < s.size() - 1 && s[j + 1] < target) ++j;
    const double seg = s[j + 1] - s[j];
    const double a = seg > 0 ? (target - s[j]) / seg : 0.0;
    out.push_back(dense[j] + a * (dense[(j + 1) % dense.size()] - dense[j]));
  }
  return out;
}

double polyline_length_closed(const std::vector<Eigen::Vector2d>& p) {
  double l = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) l += (p[(i + 1) % p.size()] - p[i]).norm();
  return l;
}

}  // namespace

Result<Trajectory> Trajectory::from_control_points(std::string kind,
                                                   std::vector<Eigen::Vector2d> control,
                                                   bool periodic, double speed_mps,
                                                   const TrajectoryOptions& options) {
  Trajectory t;
  t.kind_ = std::move(kind);
  t.control_ = std::move(control);
  t.periodic_ = periodic;
  t.num_segments_ = periodic ? static_cast<int>(t.control_.size())
                             : static_cast<int>(t.control_.size()) - 3;
  t.options_ = options;
  t.start_ns_ = options.start_ns;
  t.speed_mps_ = speed_mps;
  // Arc length of the spline (dense sampling), then the time scale that
  // gives the requested mean speed.
  double len = 0.0;
  Eigen::Vector2d prev, p, dp, ddp;
  const int samples = t.num_segments_ * 64;
  t.u_rate_ = 1.0;
  t.eval(0.0, &prev, &dp, &ddp);
  for (int k = 1; k <= samples; ++k) {
    t.eval(static_cast<double>(k) * t.num_segments_ / samples, &p, &dp, &ddp);
    len += (p - prev).norm();
    prev = p;
  }
  t.length_m_ = len;
  t.u_rate_ = speed_mps * t.num_segments_ / len;
  return t;
}

Result<Trajectory> Trajectory::make_loop(double length_m, double speed_mps,
                                         const TrajectoryOptions& options) {
  if (auto s = check_common(length_m, speed_mps, options); !s) return s.error();
  // Rounded rectangle, width a = 2 b, corner radius R (default b / 4):
  // perimeter = 2 (a + b) - (8 - 2 pi) R = 6 b - (8 - 2 pi) R.
  const double R_opt = options.corner_radius_m;
  double b = length_m / (6.0 - (8.0 - 2.0 * M_PI) / 4.0), R = b / 4.0;
  if (R_opt != 0.0) {
    b = (length_m + (8.0 - 2.0 * M_PI) * R_opt) / 6.0;
    if (!(R_opt >= 2.0 && R_opt <= b / 2.0))
      return fail(fmt::format("trajectory corner_radius_m: must be 0 or in [2, {:.1f}] m for a {} m loop, got {}",
                              b / 2.0, length_m, R_opt));
    R = R_opt;
  }
  const double a = 2.0 * b;
  std::vector<Eigen::Vector2d> dense;
  const double hx = a / 2 - R, hy = b / 2 - R;
  // Counter-clockwise from the middle of the bottom side.
  auto straight = [&](Eigen::Vector2d p0, Eigen::Vector2d p1) {
    for (int k = 0; k < 200; ++k) dense.push_back(p0 + (p1 - p0) * (k / 200.0));
  };
  auto arc = [&](Eigen::Vector2d c, double a0) {
    for (int k = 0; k < 100; ++k) {
      const double ang = a0 + (M_PI / 2) * (k / 100.0);
      dense.push_back(c + R * Eigen::Vector2d(std::cos(ang), std::sin(ang)));
    }
  };
  straight({0, -b / 2}, {hx, -b / 2});
  arc({hx, -hy}, -M_PI / 2);
  straight({a / 2, -hy}, {a / 2, hy});
  arc({hx, hy}, 0.0);
  straight({hx, b / 2}, {-hx, b / 2});
  arc({-hx, hy}, M_PI / 2);
  straight({-a / 2, hy}, {-a / 2, -hy});
  arc({-hx, -hy}, M_PI);
  straight({-hx, -b / 2}, {0, -b / 2});
  const int n = std::max(16, static_cast<int>(std::lround(length_m / 4.0)));
  return from_control_points("loop", resample_closed(dense, n), true, speed_mps, options);
}

Result<Trajectory> Trajectory::make_straight(double length_m, double speed_mps,
                                             const TrajectoryOptions& options) {
  if (auto s = check_common(length_m, speed_mps, options); !s) return s.error();
  // P_k = (k - 1) h reproduces C(u) = u h exactly (uniform B-splines are
  // linear-precise): x runs from 0 to length_m.
  const int n = std::max(4, static_cast<int>(std::lround(length_m / 5.0)));
  const double h = length_m / n;
  std::vector<Eigen::Vector2d> control;
  for (int k = 0; k <= n + 2; ++k) control.emplace_back((k - 1) * h, 0.0);
  return from_control_points("straight", std::move(control), false, speed_mps, options);
}

Result<Trajectory> Trajectory::make_figure_eight(double length_m, double speed_mps,
                                                 const TrajectoryOptions& options) {
  if (auto s = check_common(length_m, speed_mps, options); !s) return s.error();
  // Lemniscate of Gerono x = A sin(phi), y = A sin(phi) cos(phi), scaled to length.
  std::vector<Eigen::Vector2d> dense;
  for (int k = 0; k < 4000; ++k) {
    const double phi = 2.0 * M_PI * k / 4000.0;
    dense.emplace_back(std::sin(phi), std::sin(phi) * std::cos(phi));
  }
  const double scale = length_m / polyline_length_closed(dense);
  for (auto& p : dense) p *= scale;
  const int n = std::max(16, static_cast<int>(std::lround(length_m / 4.0)));
  return from_control_points("figure-eight", resample_closed(dense, n), true, speed_mps, options);
}

Result<Trajectory> Trajectory::make(const std::string& kind, double length_m, double speed_mps,
                                    const TrajectoryOptions& options) {
  if (kind == "loop") return make_loop(length_m, speed_mps, options);
  if (kind == "straight") return make_straight(length_m, speed_mps, options);
  if (kind == "figure-eight" || kind == "figure8") {
    return make_figure_eight(length_m, speed_mps, options);
  }
  return fail(fmt::format("trajectory: unknown kind '{}' (expected loop, straight, figure-eight)",
                          kind));
}

void Trajectory::eval(double u, Eigen::Vector2d* p, Eigen::Vector2d* dp,
                      Eigen::Vector2d* ddp) const {
  const int n = static_cast<int>(control_.size());
  if (periodic_) {
    u = std::fmod(u, static_cast<double>(num_segments_));
    if (u < 0.0) u += num_segments_;
  }
  const int seg = std::clamp(static_cast<int>(std::floor(u)), 0, num_segments_ - 1);
  const double sl = std::clamp(u - seg, 0.0, 1.0);
  const double t = sl, t2 = t * t, t3 = t2 * t, mt = 1.0 - t;
  const double B[4] = {mt * mt * mt / 6.0, (3 * t3 - 6 * t2 + 4) / 6.0,
                       (-3 * t3 + 3 * t2 + 3 * t + 1) / 6.0, t3 / 6.0};
  const double dB[4] = {-mt * mt / 2.0, (3 * t2 - 4 * t) / 2.0, (-3 * t2 + 2 * t + 1) / 2.0,
                        t2 / 2.0};
  const double ddB[4] = {mt, 3 * t - 2, -3 * t + 1, t};
  p->setZero();
  dp->setZero();
  ddp->setZero();
  for (int k = 0; k < 4; ++k) {
    const int idx = periodic_ ? ((seg - 1 + k) % n + n) % n : seg + k;
    *p += B[k] * control_[idx];
    *dp += dB[k] * control_[idx];
    *ddp += ddB[k] * control_[idx];
  }
}

double Trajectory::param(TimeNs t) const {
  const double dt = static_cast<double>(t - start_ns_) * 1e-9;
  double u = dt * u_rate_;
  if (periodic_) {
    u = std::fmod(u, static_cast<double>(num_segments_));
    if (u < 0) u += num_segments_;
  }
  return u;
}

TimeNs Trajectory::end_ns() const { return start_ns_ + s_to_ns(duration_s()); }

Eigen::Isometry3d Trajectory::T_world_rig(TimeNs t) const {
  Eigen::Vector2d p, dp, ddp;
  eval(param(t), &p, &dp, &ddp);
  const double yaw = std::atan2(dp.y(), dp.x());
  const double ts = static_cast<double>(t - start_ns_) * 1e-9;
  const double amp = options_.wobble_deg * M_PI / 180.0;
  const double roll = amp * std::sin(2.0 * M_PI * ts / 2.7);
  const double pitch = amp * std::sin(2.0 * M_PI * ts / 3.9 + 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(p.x(), p.y(), options_.height_m);
  return T;
}

Eigen::Vector3d Trajectory::velocity_world(TimeNs t) const {
  Eigen::Vector2d p, dp, ddp;
  const double u = param(t);
  if (!periodic_ && (u < 0.0 || u > num_segments_)) return Eigen::Vector3d::Zero();
  eval(u, &p, &dp, &ddp);
  return Eigen::Vector3d(dp.x() * u_rate_, dp.y() * u_rate_, 0.0);
}

Eigen::Vector3d Trajectory::angular_velocity_rig(TimeNs t) const {
  const TimeNs h = 100'000;  // 0.1 ms
  const Eigen::Matrix3d R0 = T_world_rig(t - h).linear(), R1 = T_world_rig(t + h).linear();
  const Eigen::AngleAxisd aa(R0.transpose() * R1);
  return aa.axis() * aa.angle() / (2e-9 * h);
}

std::vector<Eigen::Vector2d> Trajectory::path_xy(double step_m) const {
  std::vector<Eigen::Vector2d> out;
  Eigen::Vector2d p, dp, ddp, last;
  const int samples = num_segments_ * 64;
  eval(0.0, &last, &dp, &ddp);
  out.push_back(last);
  for (int k = 1; k <= samples; ++k) {
    eval(static_cast<double>(k) * num_segments_ / samples, &p, &dp, &ddp);
    if ((p - last).norm() >= step_m) {
      out.push_back(p);
      last = p;
    }
  }
  return out;
}

}  // namespace omnislam::sim
