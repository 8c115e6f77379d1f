#include "fusion/depth/depth_registrar.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "fusion/depth/angular_index.hpp"
#include "fusion/depth/plane_fit.hpp"

namespace omnislam::depth {
namespace {

constexpr double kMaxCone = 175.0 * M_PI / 180.0;
constexpr TimeNs kNoMotionKey = std::numeric_limits<TimeNs>::min();
constexpr std::size_t kMaxClouds = 4;          ///< rig clouds kept (scan x exposure)
constexpr std::size_t kMaxViewsPerCamera = 2;  ///< camera views kept: 2 per camera + 2

/// Accumulates wall time (steady clock: cheap enough to wrap every feature).
class Stopwatch {
 public:
  explicit Stopwatch(double* acc) : acc_(acc), t0_(std::chrono::steady_clock::now()) {}
  ~Stopwatch() { *acc_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  double* acc_;
  std::chrono::steady_clock::time_point t0_;
};

/// Row i of R p + t, written out so that it inlines (Eigen's fixed-size
/// product did not, here); same operations in the same order as Eigen's
/// (R * p + t)(i), so the results are bit-identical.
inline float affine_row(const Eigen::Matrix3f& R, const Eigen::Vector3f& t, const Eigen::Vector3f& p, int i) {
  return R(i, 0) * p.x() + R(i, 1) * p.y() + R(i, 2) * p.z() + t(i);
}

inline Eigen::Vector3f affine(const Eigen::Matrix3f& R, const Eigen::Vector3f& t, const Eigen::Vector3f& p) {
  return {affine_row(R, t, p, 0), affine_row(R, t, p, 1), affine_row(R, t, p, 2)};
}

bool valid_point(const Eigen::Vector3f& p) {
  return p.allFinite() && p.squaredNorm() > 1e-12f;
}

}  // namespace

const char* to_string(DepthStatus s) {
  switch (s) {
    case DepthStatus::kOk: return "OK";
    case DepthStatus::kNoReturn: return "NO_RETURN";
    case DepthStatus::kTooSparse: return "TOO_SPARSE";
    case DepthStatus::kPoorFit: return "POOR_FIT";
    case DepthStatus::kGrazing: return "GRAZING";
    case DepthStatus::kSpread: return "SPREAD";
    case DepthStatus::kOutOfRange: return "OUT_OF_RANGE";
    case DepthStatus::kStaleScan: return "STALE_SCAN";
    case DepthStatus::kInvalidInput: return "INVALID_INPUT";
    case DepthStatus::kOcclusionEdge: return "OCCLUSION_EDGE";
  }
  return "?";
}

struct DepthRegistrar::StoredScan {
  LidarScan scan;
  TimeNs t_begin = 0;  ///< sweep interval [ns]
  TimeNs t_end = 0;
  double radius_rad = 0;
};

struct DepthRegistrar::RigCloud {
  std::uint64_t scan_seq = 0;
  TimeNs stamp_ns = 0;
  TimeNs key = 0;  ///< exposure (or kNoMotionKey)
  std::uint64_t pose_version = 0;
  std::vector<Eigen::Vector3f> p_rig;  ///< at the exposure time
  /// Where the LiDAR's centre was when it measured each point, in the rig
  /// frame at the exposure time: origin_rig[origin[i]] (origin empty: all
  /// points share origin_rig[0]).
  std::vector<Eigen::Vector3f> origin_rig;
  std::vector<std::uint32_t> origin;
};

struct DepthRegistrar::CameraView {
  std::uint64_t scan_seq = 0;
  TimeNs stamp_ns = 0;
  TimeNs key = 0;
  std::uint64_t pose_version = 0;
  int camera = 0;
  std::vector<Eigen::Vector3f> bearing;  ///< bearing_cam of each point
  std::vector<float> range;              ///< |p_cam| [m]
  std::vector<std::uint32_t> origin;     ///< per point: index into origin_cam (empty: all 0)
  std::vector<Eigen::Vector3f> origin_cam;  ///< the LiDAR's centre(s) when it measured the points, camera frame
  std::unique_ptr<AngularIndex> index;
};

double effective_fov_rad(const Camera& camera) {
  double max_angle = 0;
  auto probe = [&](double u, double v) {
    Eigen::Vector3d b;
    if (camera.unproject(Eigen::Vector2d(u, v), &b)) max_angle = std::max(max_angle, std::acos(std::clamp(b.z(), -1.0, 1.0)));
  };
  const double w = camera.width(), h = camera.height();
  const double step_u = std::max(1.0, w / 256), step_v = std::max(1.0, h / 256);
  for (double u = -0.5; u <= w - 0.5; u += step_u) {
    probe(u, -0.5 + 1e-6);
    probe(u, h - 0.5 - 1e-6);
  }
  for (double v = -0.5; v <= h - 0.5; v += step_v) {
    probe(-0.5 + 1e-6, v);
    probe(w - 0.5 - 1e-6, v);
  }
  for (int i = 0; i <= 32; ++i)
    for (int j = 0; j <= 32; ++j) probe(-0.5 + w * i / 32.0, -0.5 + h * j / 32.0);
  const ValidArea& a = camera.valid_area();
  if (a.has_circle()) {
    for (int k = 0; k < 720; ++k) {
      const double phi = 2 * M_PI * k / 720;
      probe(a.circle_cx + 0.999 * a.circle_radius * std::cos(phi),
            a.circle_cy + 0.999 * a.circle_radius * std::sin(phi));
    }
  }
  return std::min(max_angle, a.max_angle_rad);
}

double estimate_beam_spacing_rad(const LidarScan& scan) {
  if (scan.ring.empty() || scan.ring.size() != scan.p_lidar.size()) return 0;
  constexpr std::size_t kMaxRings = 1024;
  constexpr std::size_t kPerRing = 128;
  // A pseudo-random 1/16 of the points (a fixed stride would alias with the
  // ring order of the points), at most kPerRing per ring.
  std::vector<std::vector<double>> per_ring(kMaxRings);
  for (std::size_t i = 0; i < scan.p_lidar.size(); ++i) {
    if (((static_cast<std::uint32_t>(i) * 2654435761u) >> 28) != 0) continue;
    const std::uint16_t ring = scan.ring[i];
    if (ring >= kMaxRings || per_ring[ring].size() >= kPerRing) continue;
    const Eigen::Vector3f& p = scan.p_lidar[i];
    if (!valid_point(p)) continue;
    per_ring[ring].push_back(std::atan2(p.z(), std::hypot(p.x(), p.y())));
  }
  std::map<std::uint16_t, std::vector<double>> elevations;
  for (std::size_t r = 0; r < kMaxRings; ++r)
    if (!per_ring[r].empty()) elevations[static_cast<std::uint16_t>(r)] = std::move(per_ring[r]);
  std::vector<double> medians;
  for (auto& [ring, e] : elevations) {
    if (e.size() < 5) continue;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    medians.push_back(e[e.size() / 2]);
  }
  if (medians.size() < 2) return 0;
  std::sort(medians.begin(), medians.end());
  std::vector<double> gaps;
  for (std::size_t i = 1; i < medians.size(); ++i) gaps.push_back(medians[i] - medians[i - 1]);
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  return gaps[gaps.size() / 2];
}

DepthRegistrar::DepthRegistrar(const DepthConfig& config, const Rig& rig)
    : config_(config), poses_(config.max_extrapolation_ns) {
  T_rig_lidar_ = rig.lidar->T_rig_lidar;
  for (const RigCamera& rc : rig.cameras) {
    CameraGeometry g;
    g.camera = rc.camera;
    const Eigen::Isometry3d T_cam_rig = rc.T_rig_cam.inverse();
    g.R_cam_rig = T_cam_rig.linear().cast<float>();
    g.t_cam_rig = T_cam_rig.translation().cast<float>();
    g.cone_rad = std::min(kMaxCone, effective_fov_rad(rc.camera) + config.max_angular_radius_rad);
    cameras_.push_back(std::move(g));
  }
}

DepthRegistrar::~DepthRegistrar() = default;

Result<std::unique_ptr<DepthRegistrar>> DepthRegistrar::create(const DepthConfig& config, const Rig& rig) {
  if (auto s = config.validate(); !s) return s.error();
  if (rig.cameras.empty()) return fail("rig: no cameras");
  if (!rig.lidar) return fail("rig: no LiDAR (T_rig_lidar is needed for depth registration)");
  for (std::size_t i = 0; i < rig.cameras.size(); ++i)
    if (auto s = rig.cameras[i].camera.validate(); !s)
      return s.error().context(fmt::format("rig: camera {} ({})", i, rig.cameras[i].name));
  return std::unique_ptr<DepthRegistrar>(new DepthRegistrar(config, rig));
}

Status DepthRegistrar::add_pose(TimeNs t, const Eigen::Isometry3d& T_world_rig) {
  if (auto s = poses_.add(t, T_world_rig); !s) return s;
  ++pose_version_;
  return {};
}

Result<DepthRegistrar::ScanReport> DepthRegistrar::add_scan(LidarScan in) {
  in.stamp_ns -= config_.lidar_clock_offset_ns;  // onto the cameras' clock
  ScanReport rep;
  const std::size_t n = in.p_lidar.size();
  rep.points_in = n;
  const std::string what = fmt::format("scan {} (stamp {} ns)", in.seq, in.stamp_ns);
  if (!in.time_offset_ns.empty() && in.time_offset_ns.size() != n)
    return fail(fmt::format("{}: {} time offsets for {} points", what, in.time_offset_ns.size(), n));
  if (!in.ring.empty() && in.ring.size() != n)
    return fail(fmt::format("{}: {} ring values for {} points", what, in.ring.size(), n));
  auto stored = std::make_shared<StoredScan>();
  LidarScan& s = stored->scan;
  s = std::move(in);
  const bool has_t = !s.time_offset_ns.empty(), has_ring = !s.ring.empty();
  // Compact in place (no copy when every point is good).
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!valid_point(s.p_lidar[i])) {
      ++rep.bad_points;
      continue;
    }
    if (kept != i) {
      s.p_lidar[kept] = s.p_lidar[i];
      if (has_t) s.time_offset_ns[kept] = s.time_offset_ns[i];
      if (has_ring) s.ring[kept] = s.ring[i];
    }
    ++kept;
  }
  s.p_lidar.resize(kept);
  if (has_t) s.time_offset_ns.resize(kept);
  if (has_ring) s.ring.resize(kept);
  if (s.p_lidar.empty())
    return fail(fmt::format("{}: no valid point ({} points, {} NaN/inf/zero)", what, n, rep.bad_points));
  stored->t_begin = stored->t_end = s.stamp_ns;
  if (has_t) {
    const auto [lo, hi] = std::minmax_element(s.time_offset_ns.begin(), s.time_offset_ns.end());
    stored->t_begin = s.stamp_ns + *lo;
    stored->t_end = s.stamp_ns + *hi;
  }
  rep.beam_spacing_rad = estimate_beam_spacing_rad(s);
  if (rep.beam_spacing_rad > 0 && config_.radius_per_beam_spacing > 0) {
    rep.radius_rad = std::clamp(config_.radius_per_beam_spacing * rep.beam_spacing_rad,
                                config_.min_angular_radius_rad, config_.max_angular_radius_rad);
  } else {
    rep.radius_rad = config_.angular_radius_rad;
  }
  stored->radius_rad = rep.radius_rad;
  // Newest last, in time order; a repeated sequence number replaces the old scan.
  scans_.erase(std::remove_if(scans_.begin(), scans_.end(),
                              [&](const auto& x) { return x->scan.seq == s.seq && x->scan.stamp_ns == s.stamp_ns; }),
               scans_.end());
  auto it = std::upper_bound(scans_.begin(), scans_.end(), s.stamp_ns,
                             [](TimeNs t, const auto& x) { return t < x->scan.stamp_ns; });
  scans_.insert(it, std::move(stored));
  while (static_cast<int>(scans_.size()) > config_.scan_buffer) scans_.pop_front();
  return rep;
}

bool DepthRegistrar::has_scan_covering(TimeNs exposure_ns) const {
  for (const auto& s : scans_)
    if (s->t_end >= exposure_ns) return true;
  return false;
}

const DepthRegistrar::StoredScan* DepthRegistrar::closest_scan(TimeNs exposure_ns, TimeNs* distance) const {
  const StoredScan* best = nullptr;
  TimeNs best_d = std::numeric_limits<TimeNs>::max();
  for (const auto& s : scans_) {
    const TimeNs d = exposure_ns < s->t_begin ? s->t_begin - exposure_ns
                     : exposure_ns > s->t_end ? exposure_ns - s->t_end
                                              : 0;
    if (d <= best_d) {  // ties: the newer scan
      best_d = d;
      best = s.get();
    }
  }
  *distance = best_d;
  return best;
}

std::shared_ptr<const DepthRegistrar::RigCloud> DepthRegistrar::rig_cloud(const StoredScan& st, TimeNs exposure_ns) {
  const LidarScan& scan = st.scan;
  // Motion known over the sweep and at the exposure? Otherwise no compensation.
  const bool motion = !poses_.empty() && poses_.at(exposure_ns) && poses_.at(st.t_begin) && poses_.at(st.t_end);
  const TimeNs key = motion ? exposure_ns : kNoMotionKey;
  const std::uint64_t version = motion ? pose_version_ : 0;
  for (const auto& c : clouds_)
    if (c->scan_seq == scan.seq && c->stamp_ns == scan.stamp_ns && c->key == key && c->pose_version == version)
      return c;
  Stopwatch sw(&timing_.deskew_s);
  // Evict first, so that the oldest cloud's buffer is reused when no one
  // else holds it (views copy what they need).
  std::vector<Eigen::Vector3f> buffer;
  while (clouds_.size() >= kMaxClouds) {
    if (clouds_.front().use_count() == 1) buffer = std::move(clouds_.front()->p_rig);
    clouds_.pop_front();
  }
  auto cloud = std::make_shared<RigCloud>();
  cloud->p_rig = std::move(buffer);
  cloud->scan_seq = scan.seq;
  cloud->stamp_ns = scan.stamp_ns;
  cloud->key = key;
  cloud->pose_version = version;
  const std::size_t n = scan.p_lidar.size();
  cloud->p_rig.resize(n);
  cloud->origin_rig.clear();
  cloud->origin.clear();
  auto transform_of = [&](TimeNs t) -> Eigen::Isometry3f {
    Eigen::Isometry3d T = T_rig_lidar_;
    if (motion) {
      if (auto rel = poses_.relative(exposure_ns, t)) T = *rel * T_rig_lidar_;
    }
    return T.cast<float>();
  };
  if (!motion || scan.time_offset_ns.empty()) {
    const Eigen::Isometry3f T = transform_of(scan.stamp_ns);
    const Eigen::Matrix3f R = T.linear();
    const Eigen::Vector3f t = T.translation();
    for (std::size_t i = 0; i < n; ++i) cloud->p_rig[i] = affine(R, t, scan.p_lidar[i]);
    cloud->origin_rig.push_back(t);
  } else if (config_.deskew_bin_ns == 0) {
    cloud->origin.resize(n);
    cloud->origin_rig.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Isometry3f T = transform_of(scan.stamp_ns + scan.time_offset_ns[i]);
      cloud->p_rig[i] = T * scan.p_lidar[i];
      cloud->origin_rig[i] = T.translation();
      cloud->origin[i] = static_cast<std::uint32_t>(i);
    }
  } else {
    const TimeNs bin = config_.deskew_bin_ns;
    const TimeNs t0 = st.t_begin - scan.stamp_ns;
    const std::size_t num_bins = static_cast<std::size_t>((st.t_end - st.t_begin) / bin) + 1;
    std::vector<Eigen::Matrix3f> R(num_bins);
    std::vector<Eigen::Vector3f> t(num_bins);
    for (std::size_t b = 0; b < num_bins; ++b) {
      const Eigen::Isometry3f T = transform_of(st.t_begin + static_cast<TimeNs>(b) * bin + bin / 2);
      R[b] = T.linear();
      t[b] = T.translation();
    }
    cloud->origin.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t b = static_cast<std::size_t>((scan.time_offset_ns[i] - t0) / bin);
      cloud->p_rig[i] = affine(R[b], t[b], scan.p_lidar[i]);
      cloud->origin[i] = static_cast<std::uint32_t>(b);
    }
    cloud->origin_rig = std::move(t);
  }
  clouds_.push_back(cloud);
  return cloud;
}

std::shared_ptr<const DepthRegistrar::CameraView> DepthRegistrar::camera_view(const StoredScan& st, int camera,
                                                                           TimeNs exposure_ns) {
  auto cloud = rig_cloud(st, exposure_ns);
  for (const auto& v : views_)
    if (v->camera == camera && v->scan_seq == cloud->scan_seq && v->stamp_ns == cloud->stamp_ns &&
        v->key == cloud->key && v->pose_version == cloud->pose_version)
      return v;
  // Evict first and reuse the oldest view's buffers (see rig_cloud()).
  std::vector<Eigen::Vector3f> bearing;
  std::vector<float> range;
  std::unique_ptr<AngularIndex> old_index;
  while (views_.size() >= kMaxViewsPerCamera * cameras_.size() + 2) {
    if (views_.front().use_count() == 1) {
      bearing = std::move(views_.front()->bearing);
      range = std::move(views_.front()->range);
      old_index = std::move(views_.front()->index);
    }
    views_.pop_front();
  }
  auto view = std::make_shared<CameraView>();
  view->bearing = std::move(bearing);
  view->range = std::move(range);
  view->bearing.clear();
  view->range.clear();
  view->origin.clear();
  view->scan_seq = cloud->scan_seq;
  view->stamp_ns = cloud->stamp_ns;
  view->key = cloud->key;
  view->pose_version = cloud->pose_version;
  view->camera = camera;
  const CameraGeometry& g = cameras_[camera];
  {
    Stopwatch sw(&timing_.transform_s);
    const float cos_cone = static_cast<float>(std::cos(g.cone_rad));
    const float r2_min = static_cast<float>(config_.min_range_m * config_.min_range_m);
    const float r2_max = static_cast<float>(config_.max_range_m * config_.max_range_m);
    const std::size_t n = cloud->p_rig.size();
    // No resize(n): zero-filling 100 k entries per camera costs more than growing.
    const std::size_t guess = n / 4 + 16;
    view->bearing.reserve(guess);
    view->range.reserve(guess);
    const float cc = cos_cone * cos_cone;
    const bool narrow = cos_cone >= 0;
    const Eigen::Matrix3f R = g.R_cam_rig;
    const Eigen::Vector3f t = g.t_cam_rig;
    const Eigen::Vector3f* const p_rig = cloud->p_rig.data();
    for (std::size_t i = 0; i < n; ++i) {
      // The camera z first (one dot product): a narrow cone drops the half
      // of the points behind the camera before the rest of the transform.
      const float z = affine_row(R, t, p_rig[i], 2);
      if (narrow && z <= 0) continue;
      const Eigen::Vector3f p(affine_row(R, t, p_rig[i], 0), affine_row(R, t, p_rig[i], 1), z);
      // In the cone: z >= cos(cone) * r, without a square root.
      const float r2 = p.squaredNorm();
      if (narrow ? z * z < cc * r2 : (z < 0 && z * z > cc * r2)) continue;
      if (r2 < r2_min || r2 > r2_max) continue;
      const float r = std::sqrt(r2);
      view->bearing.push_back(p / r);
      view->range.push_back(r);
      if (!cloud->origin.empty()) view->origin.push_back(cloud->origin[i]);
    }
  }
  view->origin_cam.clear();
  for (const Eigen::Vector3f& o : cloud->origin_rig) view->origin_cam.push_back(affine(g.R_cam_rig, g.t_cam_rig, o));
  {
    Stopwatch sw(&timing_.index_s);
    view->index = config_.index == IndexKind::kGrid
                      ? make_grid_index(view->bearing, st.radius_rad, g.cone_rad, std::move(old_index))
                      : make_kdtree_index(view->bearing);
  }
  views_.push_back(view);
  return view;
}

FeatureDepth DepthRegistrar::estimate(const CameraView& view, const Eigen::Vector3f& bearing, double radius_rad) {
  FeatureDepth d = estimate_once(view, bearing, radius_rad);
  const double wide = std::min(radius_rad * config_.widen_factor, config_.max_angular_radius_rad);
  if (d.status == DepthStatus::kTooSparse && wide > radius_rad * 1.0001) d = estimate_once(view, bearing, wide);
  return d;
}

FeatureDepth DepthRegistrar::estimate_once(const CameraView& view, const Eigen::Vector3f& bearing,
                                           double radius_rad) {
  FeatureDepth out;
  const DepthConfig& c = config_;
  // The support: one range layer of the neighbourhood, [lo, hi) in by_range_,
  // holding the point nearest to the ray (at `nearest`).
  std::size_t lo = 0, hi = 0, nearest = 0;
  // The other layers' point nearest to the ray: (angle relative to the
  // edge cone, range difference to the nearest point) for sigma_m.
  double other_ratio = 0, other_gap_m = 0;
  {
    Stopwatch sw(&timing_.query_s);
    neighbours_.clear();
    view.index->query(bearing, radius_rad, &neighbours_);
    if (neighbours_.empty()) {
      out.status = DepthStatus::kNoReturn;
      return out;
    }
    by_range_.clear();
    for (std::uint32_t i : neighbours_) by_range_.emplace_back(view.range[i], i);
    std::sort(by_range_.begin(), by_range_.end());
    // Range layers: split at every gap larger than max(abs, rel * range).
    layer_.assign(by_range_.size(), 0);
    for (std::size_t i = 1; i < by_range_.size(); ++i) {
      const double r0 = by_range_[i - 1].first;
      const bool gap = by_range_[i].first - r0 > std::max(c.split_gap_abs_m, c.split_gap_rel * r0);
      layer_[i] = layer_[i - 1] + (gap ? 1 : 0);
    }
    // The ray meets the layer of the LiDAR point nearest to it (a feature on
    // a pole in front of a wall takes the pole's depth, one beside the pole
    // the wall's) - unless another layer also has a point within the edge
    // cone around the ray: then the ray runs along an occlusion edge (or
    // through foliage, or past a point the camera cannot see from where it
    // is) and which surface it meets is a guess: OCCLUSION_EDGE.
    float nearest_chord2 = std::numeric_limits<float>::max();
    chord2_.resize(by_range_.size());
    for (std::size_t k = 0; k < by_range_.size(); ++k) {
      chord2_[k] = (view.bearing[by_range_[k].second] - bearing).squaredNorm();
      if (chord2_[k] < nearest_chord2) {
        nearest_chord2 = chord2_[k];
        nearest = k;
      }
    }
    const int layer = layer_[nearest];
    if (c.edge_cone_fraction > 0) {
      // Squared chords (2 sin(angle / 2))^2 throughout.
      const float edge = static_cast<float>(2 * std::sin(0.5 * c.edge_cone_fraction * radius_rad));
      const float edge2 = edge * edge;
      // Parallax between the LiDAR's centre L and the camera's (first
      // order): a point at range r is seen from the camera displaced by
      // L_perp / r against where the LiDAR saw it (L_perp: L's part normal
      // to the ray). So an object in front of the nearest point's layer is
      // seen shifted by S = L_perp (1/r_front - 1/r_nearest) against that
      // background, and background the LiDAR saw beside the object lies,
      // for the camera, behind the object's point F within the segment
      // [F - S, F]: a ray that near it may meet the object. The test is
      // then the distance of the ray to that segment, not to F.
      // L: where the LiDAR was when it measured the nearest point (moved
      // with the rig to the exposure, like the points).
      const std::uint32_t o = view.origin.empty() ? 0 : view.origin[by_range_[nearest].second];
      const Eigen::Vector3f L = c.edge_parallax ? view.origin_cam[o] : Eigen::Vector3f::Zero();
      const Eigen::Vector3f L_perp = L - L.dot(bearing) * bearing;
      const float inv_near = 1.0f / by_range_[nearest].first;
      for (std::size_t k = 0; k < by_range_.size(); ++k) {
        if (layer_[k] == layer) continue;
        float d2 = chord2_[k];
        if (layer_[k] < layer && d2 > edge2) {
          const Eigen::Vector3f S = L_perp * (1.0f / by_range_[k].first - inv_near);
          const Eigen::Vector3f F = view.bearing[by_range_[k].second];
          const float s2 = S.squaredNorm();
          if (s2 > 0) {
            const float t = std::clamp((F - bearing).dot(S) / s2, 0.0f, 1.0f);
            d2 = (F - t * S - bearing).squaredNorm();
          }
        }
        if (d2 <= edge2) {
          out.status = DepthStatus::kOcclusionEdge;
          return out;
        }
        const double ratio = std::sqrt(edge2 / d2);
        if (ratio > other_ratio) {
          other_ratio = ratio;
          other_gap_m = std::abs(by_range_[k].first - by_range_[nearest].first);
        }
      }
    }
    lo = nearest;
    while (lo > 0 && layer_[lo - 1] == layer) --lo;
    hi = nearest + 1;
    while (hi < by_range_.size() && layer_[hi] == layer) ++hi;
  }
  const std::size_t fg = hi - lo;
  out.support = static_cast<std::uint16_t>(std::min<std::size_t>(fg, 65535));
  if (static_cast<int>(fg) < c.min_support) {
    out.status = DepthStatus::kTooSparse;
    return out;
  }
  const double r_min = by_range_[lo].first, r_max = by_range_[hi - 1].first;
  const double r_med = by_range_[lo + fg / 2].first;
  const bool spread = r_max - r_min > std::max(c.max_spread_m, c.max_spread_rel * r_med);
  Stopwatch sw(&timing_.fit_s);
  points_.clear();
  for (std::size_t k = lo; k < hi; ++k) {
    const std::uint32_t i = by_range_[k].second;
    points_.push_back((view.bearing[i] * view.range[i]).cast<double>());
  }
  // Seed the fit with the quarter of the points nearest the ray (at least
  // min_support); the squared chords of the support are chord2_[lo, hi).
  const float* const chord2 = chord2_.data() + lo;
  seed_.assign(fg, 0);
  {
    chord2_sorted_.assign(chord2, chord2 + fg);
    const std::size_t m = std::min(fg, std::max<std::size_t>(c.min_support, fg / 4)) - 1;
    std::nth_element(chord2_sorted_.begin(), chord2_sorted_.begin() + m, chord2_sorted_.end());
    for (std::size_t k = 0; k < fg; ++k) seed_[k] = chord2[k] <= chord2_sorted_[m];
  }
  PlaneFit fit;
  if (!fit_plane_robust(points_, seed_, &fit) || fit.inliers < c.min_support || fit.collinear) {
    out.status = DepthStatus::kTooSparse;
    return out;
  }
  out.support = static_cast<std::uint16_t>(std::min(fit.inliers, 65535));
  const Eigen::Vector3d b = bearing.cast<double>().normalized();
  const RayHit hit = intersect(fit, b, c.range_noise_floor_m, c.bearing_sigma_rad);
  // The point nearest the ray must lie on the plane, else the ray meets
  // another surface than the one fitted (a corner or an edge).
  if (!fit.inlier[nearest - lo]) {
    out.status = DepthStatus::kPoorFit;
    return out;
  }
  // A poor plane over a wide range interval is clutter or an edge (SPREAD);
  // a good plane that explains a wide interval is seen at a grazing angle.
  if (fit.rms_m > std::max(c.max_plane_rms_m, c.max_plane_rms_rel * r_med)) {
    out.status = spread ? DepthStatus::kSpread : DepthStatus::kPoorFit;
    return out;
  }
  if (hit.cos_incidence < std::cos(c.max_incidence_rad)) {
    out.status = DepthStatus::kGrazing;
    return out;
  }
  if (spread) {
    out.status = DepthStatus::kSpread;
    return out;
  }
  if (!(hit.range_m > c.min_range_m) || hit.range_m > c.max_range_m) {
    out.status = DepthStatus::kOutOfRange;
    return out;
  }
  // The hit must lie within the support's range interval (plus one split gap).
  const double tol = std::max(c.split_gap_abs_m, c.split_gap_rel * r_med);
  if (hit.range_m < r_min - tol || hit.range_m > r_max + tol) {
    out.status = DepthStatus::kPoorFit;
    return out;
  }
  out.status = DepthStatus::kOk;
  out.range_m = static_cast<float>(hit.range_m);
  // Near another layer the ray may meet that surface instead (within about
  // a LiDAR point of a silhouette the scan cannot tell): sigma_m grows with
  // the gap to it, weighted by how near it is (edge cone / its angle).
  const double s_edge = c.edge_sigma_factor * other_ratio * other_gap_m;
  out.sigma_m = static_cast<float>(std::sqrt(hit.sigma_m * hit.sigma_m + s_edge * s_edge));
  return out;
}

Result<FrameDepth> DepthRegistrar::register_features(int camera_index, TimeNs exposure_ns,
                                                     const std::vector<Eigen::Vector3f>& bearing_cam) {
  if (camera_index < 0 || camera_index >= num_cameras())
    return fail(fmt::format("camera index {} is not in the rig ({} cameras)", camera_index, num_cameras()));
  FrameDepth out;
  out.depths.resize(bearing_cam.size());
  TimeNs distance = 0;
  const StoredScan* scan = closest_scan(exposure_ns, &distance);
  if (scan) {
    out.scan_stamp_ns = scan->scan.stamp_ns;
    out.scan_seq = scan->scan.seq;
    out.radius_rad = scan->radius_rad;
  }
  if (!scan || distance > config_.max_scan_age_ns) {
    for (std::size_t i = 0; i < bearing_cam.size(); ++i) {
      const float nb = bearing_cam[i].norm();
      out.depths[i].status = (std::isfinite(nb) && std::abs(nb - 1.0f) <= 1e-3f) ? DepthStatus::kStaleScan
                                                                                 : DepthStatus::kInvalidInput;
    }
    return out;
  }
  auto view = camera_view(*scan, camera_index, exposure_ns);
  out.motion_compensated = view->key != kNoMotionKey;
  for (std::size_t i = 0; i < bearing_cam.size(); ++i) {
    const Eigen::Vector3f& b = bearing_cam[i];
    const float nb = b.norm();
    if (!b.allFinite() || !(std::abs(nb - 1.0f) <= 1e-3f)) {
      out.depths[i].status = DepthStatus::kInvalidInput;
      continue;
    }
    out.depths[i] = estimate(*view, b / nb, scan->radius_rad);
  }
  return out;
}

}  // namespace omnislam::depth
