#include "services/depth_registration/depth_node.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "common/msg/validate.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::depth {

msg::DepthStatus to_msg(DepthStatus s) {
  // Same order as idl/omnislam/features.idl (checked in tests/depth).
  return static_cast<msg::DepthStatus>(static_cast<int>(s));
}

Result<LidarScan> scan_from_msg(const msg::PointCloud& m, const std::string& what) {
  if (auto s = msg::validate(m, what); !s) return s.error();
  LidarScan scan;
  scan.stamp_ns = m.trace().exposure_ns();
  scan.seq = m.scan_seq();
  const std::size_t n = m.num_points();
  scan.p_lidar.resize(n);
  for (std::size_t i = 0; i < n; ++i) scan.p_lidar[i] = Eigen::Vector3f(m.xyz()[3 * i], m.xyz()[3 * i + 1], m.xyz()[3 * i + 2]);
  scan.time_offset_ns.assign(m.time_offset_ns().begin(), m.time_offset_ns().end());
  scan.ring.assign(m.ring().begin(), m.ring().end());
  return scan;
}

std::vector<Eigen::Vector3f> bearings_from_msg(const msg::FeatureSet& m) {
  std::vector<Eigen::Vector3f> b;
  b.reserve(m.features().size());
  for (const auto& f : m.features()) b.emplace_back(f.bearing_cam()[0], f.bearing_cam()[1], f.bearing_cam()[2]);
  return b;
}

msg::DepthSet depth_set_to_msg(const msg::FeatureSet& in, const FrameDepth& d, const std::string& stage,
                               TimeNs stage_stamp_ns) {
  msg::DepthSet out;
  out.trace(in.trace());
  msg::add_stage(out.trace(), stage, stage_stamp_ns);
  out.camera_index(in.camera_index());
  out.scan_stamp_ns(d.scan_stamp_ns);
  out.depths().resize(in.features().size());
  for (std::size_t i = 0; i < in.features().size(); ++i) {
    msg::FeatureDepth& o = out.depths()[i];
    o.feature_id(in.features()[i].id());
    const FeatureDepth& x = d.depths[i];
    o.range_m(x.range_m);
    o.sigma_m(x.sigma_m);
    o.status(to_msg(x.status));
    o.support(x.support);
  }
  return out;
}

DepthNode::DepthNode(Options options, NodeSink sink) : options_(std::move(options)), sink_(std::move(sink)) {}

Status DepthNode::set_rig(const Rig& rig) {
  auto r = DepthRegistrar::create(options_.depth, rig);
  if (!r) {
    registrar_.reset();
    return r.error().context(topics::kRigCalibration);
  }
  registrar_ = std::move(*r);
  return {};
}

void DepthNode::on_scan(const msg::PointCloud& m) {
  sink_.count("scans_in", 1);
  if (!registrar_) return;
  auto scan = scan_from_msg(m, topics::kLidarScan);
  if (!scan) {
    sink_.count("bad_scans", 1);
    sink_.warn(scan.error().message);
    return;
  }
  auto rep = registrar_->add_scan(std::move(*scan));
  if (!rep) {
    sink_.count("bad_scans", 1);
    sink_.warn(std::string(topics::kLidarScan) + ": " + rep.error().message);
    return;
  }
  if (rep->bad_points > 0) {
    sink_.count("bad_points", rep->bad_points);
    sink_.warn(fmt::format("{}: scan {}: {} of {} points NaN/inf/zero, dropped", topics::kLidarScan, m.scan_seq(),
                           rep->bad_points, rep->points_in));
  }
}

void DepthNode::on_pose(const msg::RigPose& m) {
  sink_.count("poses_in", 1);
  if (!registrar_ || !options_.use_poses) return;
  if (!latest_pose_ns_ || m.trace().exposure_ns() > *latest_pose_ns_) latest_pose_ns_ = m.trace().exposure_ns();
  if (auto s = msg::validate(m, topics::kRigPose); !s) {
    sink_.count("bad_poses", 1);
    sink_.warn(s.message());
    return;
  }
  if (m.state() == msg::TRACKING_INITIALISING) return;
  auto T = msg::from_msg(m.T_world_rig(), std::string(topics::kRigPose) + ": T_world_rig");
  if (!T) {
    sink_.count("bad_poses", 1);
    sink_.warn(T.error().message);
    return;
  }
  if (auto s = registrar_->add_pose(m.trace().exposure_ns(), *T); !s) {
    sink_.count("bad_poses", 1);
    sink_.warn(std::string(topics::kRigPose) + ": " + s.message());
  }
}

msg::DepthSet DepthNode::answer(const msg::FeatureSet& m) {
  const auto bearings = bearings_from_msg(m);
  auto res = registrar_->register_features(static_cast<int>(m.camera_index()), m.trace().exposure_ns(), bearings);
  // The camera index was checked before.
  FrameDepth d = res ? std::move(*res) : FrameDepth{};
  if (!res) d.depths.assign(bearings.size(), FeatureDepth{0, 0, DepthStatus::kInvalidInput, 0});
  std::size_t ok = 0, stale = 0;
  for (const auto& x : d.depths) {
    ok += x.status == DepthStatus::kOk;
    stale += x.status == DepthStatus::kStaleScan;
  }
  // A silent LiDAR is said once when it goes and once when it is back (it
  // was one warning per camera per frame: 594 lines for a 10 s outage).
  if (stale > 0) {
    sink_.count("stale_scans", 1);
    if (!stale_since_frame_) {
      stale_since_frame_ = m.trace().frame_seq();
      sink_.gauge("lidar_silent", 1);
      sink_.warn(fmt::format("{}: frame {} (exposure {} ns): no scan within {} ms: the LiDAR is silent, features go "
                             "without depth (the map keeps the metric scale); counted in stale_scans, said again "
                             "when the LiDAR returns",
                             topics::camera_features(m.camera_index()), m.trace().frame_seq(), m.trace().exposure_ns(),
                             options_.depth.max_scan_age_ns / 1'000'000));
    }
  } else if (stale_since_frame_ && res && d.scan_stamp_ns != 0) {
    sink_.info(fmt::format("{}: frame {} (exposure {} ns): scans are back (silent since frame {})",
                           topics::camera_features(m.camera_index()), m.trace().frame_seq(), m.trace().exposure_ns(),
                           *stale_since_frame_));
    stale_since_frame_.reset();
    sink_.gauge("lidar_silent", 0);
  }
  if (res && d.scan_stamp_ns != 0 && !d.motion_compensated && registrar_->has_poses()) {
    // Poses arrive but do not reach the sweep or the exposure: the scan is
    // used without de-skew (its points up to a sweep's motion off).
    sink_.count("depth_sets_not_deskewed", 1);
    if (!warned_not_deskewed_) {
      warned_not_deskewed_ = true;
      sink_.warn(fmt::format("{}: frame {} (exposure {} ns): scan {} not de-skewed: the poses received do not reach "
                             "its sweep or the exposure within depth.max_extrapolation_ns ({} ms); counted in "
                             "depth_sets_not_deskewed, warned once",
                             topics::camera_features(m.camera_index()), m.trace().frame_seq(),
                             m.trace().exposure_ns(), d.scan_seq, options_.depth.max_extrapolation_ns / 1'000'000));
    }
  }
  sink_.count("features_in", bearings.size());
  sink_.count("features_with_depth", ok);
  sink_.count("depth_sets_out", 1);
  const TimeNs e = m.trace().exposure_ns();
  if (answered_.empty() || answered_.back() < e) answered_.push_back(e);
  while (answered_.size() > 4) answered_.pop_front();
  return depth_set_to_msg(m, d, options_.stage, now_ns());
}

bool DepthNode::needs_pose(const msg::FeatureSet& set, TimeNs arrived_ns, TimeNs steady_now_ns) {
  if (options_.pose_wait_ns <= 0 || !options_.use_poses || !latest_pose_ns_) return false;
  const TimeNs e = set.trace().exposure_ns();
  std::optional<TimeNs> previous;  // the newest frame answered before this one
  for (TimeNs a : answered_)
    if (a < e) previous = a;
  if (!previous || *latest_pose_ns_ >= *previous) return false;
  if (steady_now_ns - arrived_ns < options_.pose_wait_ns) return true;
  sink_.count("pose_wait_timeouts", 1);
  sink_.warn(fmt::format("{}: frame {} (exposure {} ns): no pose for the frame at {} ns within {} ms; "
                         "depth without it",
                         topics::camera_features(set.camera_index()), set.trace().frame_seq(), e, *previous,
                         options_.pose_wait_ns / 1'000'000));
  return false;
}

std::vector<msg::DepthSet> DepthNode::on_features(const msg::FeatureSet& m, TimeNs steady_now_ns) {
  sink_.count("feature_sets_in", 1);
  std::vector<msg::DepthSet> out;
  if (!registrar_) {
    sink_.count("no_calibration", 1);
    return out;
  }
  const std::string what = topics::camera_features(m.camera_index());
  if (static_cast<int>(m.camera_index()) >= registrar_->num_cameras()) {
    sink_.count("unknown_camera", 1);
    sink_.warn(fmt::format("{}: camera_index {} is not in the rig ({} cameras); no depth", what, m.camera_index(),
                           registrar_->num_cameras()));
    return out;
  }
  if (auto s = msg::validate(m, what); !s) {
    // Answered anyway: each bad feature gets INVALID_INPUT, the others depth.
    sink_.count("bad_feature_sets", 1);
    sink_.warn(s.message());
  }
  if (!registrar_->has_scan_covering(m.trace().exposure_ns()) && options_.wait_for_scan_ns > 0) {
    pending_.push_back({m, steady_now_ns});
    sink_.count("waited_for_scan", 1);
    return poll(steady_now_ns);
  }
  if (needs_pose(m, steady_now_ns, steady_now_ns)) {
    sink_.count("waited_for_pose", 1);
    pending_.push_back({m, steady_now_ns});
    return poll(steady_now_ns);
  }
  out = poll(steady_now_ns);
  out.push_back(answer(m));
  return out;
}

std::vector<msg::DepthSet> DepthNode::poll(TimeNs steady_now_ns) {
  std::vector<msg::DepthSet> out;
  if (!registrar_) return out;
  // In arrival order: a set is answered when covered or when its wait ran out.
  while (!pending_.empty()) {
    const Pending& p = pending_.front();
    if (!registrar_->has_scan_covering(p.set.trace().exposure_ns()) &&
        steady_now_ns - p.arrived_ns < options_.wait_for_scan_ns)
      break;
    if (needs_pose(p.set, p.arrived_ns, steady_now_ns)) break;
    out.push_back(answer(p.set));
    pending_.pop_front();
  }
  return out;
}

}  // namespace omnislam::depth
