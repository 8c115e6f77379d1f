#include "services/pose_optimiser/optimiser_node.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <unordered_set>

#include <fmt/format.h>

#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::optimiser {

namespace {

constexpr std::int64_t kDescriptorKeepFrames = 10;  // unmapped features' descriptors kept this long unseen
constexpr std::size_t kMaxProblemsPerWarning = 3;

bool tracking(msg::TrackingState s) {
  return s == msg::TRACKING_METRIC || s == msg::TRACKING_UP_TO_SCALE || s == msg::TRACKING_RELOCALISED;
}

const char* state_name(msg::TrackingState s) {
  switch (s) {
    case msg::TRACKING_INITIALISING: return "INITIALISING";
    case msg::TRACKING_METRIC: return "METRIC";
    case msg::TRACKING_UP_TO_SCALE: return "UP_TO_SCALE";
    case msg::TRACKING_LOST: return "LOST";
    case msg::TRACKING_RELOCALISED: return "RELOCALISED";
    case msg::TRACKING_DEGRADED: return "DEGRADED";
  }
  return "?";
}

bool same_extrinsics(const estimation::RigExtrinsics& a, const estimation::RigExtrinsics& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].matrix() != b[i].matrix()) return false;
  return true;
}

}  // namespace

msg::TrackingState to_msg_state(estimation::TrackingStatus status, bool metric) {
  using S = estimation::TrackingStatus;
  switch (status) {
    case S::initialising: return msg::TRACKING_INITIALISING;
    case S::tracking_metric: return metric ? msg::TRACKING_METRIC : msg::TRACKING_UP_TO_SCALE;
    case S::tracking_up_to_scale: return msg::TRACKING_UP_TO_SCALE;
    case S::lost: return msg::TRACKING_LOST;
    case S::relocalised: return msg::TRACKING_RELOCALISED;
    case S::degraded: return msg::TRACKING_DEGRADED;
  }
  return msg::TRACKING_LOST;
}

Status OptimiserNode::Options::validate() const {
  if (map_snapshot_every < 1) return fail("optimiser.map_snapshot_every: must be >= 1, got 0");
  if (stage.empty() || stage.size() > 32) return fail("optimiser.stage: must be 1..32 characters, got '" + stage + "'");
  if (!(std::isfinite(resume_max_gap_s) && resume_max_gap_s > 0))
    return fail(fmt::format("optimiser.resume_max_gap_s: must be a finite number > 0, got {}", resume_max_gap_s));
  return odometry.validate();
}

OptimiserNode::OptimiserNode(Options options, NodeSink sink) : options_(std::move(options)), sink_(std::move(sink)) {}

void OptimiserNode::bump(const std::string& counter, std::uint64_t n) {
  counters_[counter] += n;
  sink_.count(counter, n);
}

void OptimiserNode::set_gauge(const std::string& name, std::uint64_t value) {
  counters_[name] = value;
  sink_.gauge(name, value);
}

Status OptimiserNode::set_rig(const Rig& rig) {
  estimation::RigExtrinsics T;
  for (const RigCamera& c : rig.cameras) T.push_back(c.T_rig_cam);
  if (odometry_ && same_extrinsics(T, T_rig_cam_)) {
    bump("calibrations_unchanged");
    return {};
  }
  auto odo = estimation::PanoramicOdometry::create(rig, options_.odometry);
  if (!odo) {
    bump("calibrations_rejected");
    return odo.error().context(topics::kRigCalibration);
  }
  const bool restart = odometry_.has_value();
  odometry_.emplace(std::move(*odo));
  last_extrinsics_report_.reset();
  T_rig_cam_ = std::move(T);
  if (restart) {
    // The new map's world = the rig at its initialising frame; anchor it at
    // the last published pose so that the trajectory stays continuous.
    bump("map_restarts");
    sink_.warn(fmt::format("{}: new calibration with {} cameras and other extrinsics: the map restarts "
                           "(trajectory anchored at the last pose, map_version from {})",
                           topics::kRigCalibration, rig.cameras.size(), last_published_version_ + 1));
    anchor_.restart();
    map_version_offset_ = std::max(last_published_version_, map_version_offset_ + odom_map_version_);
    odom_map_version_ = 0;
    need_full_snapshot_ = true;
    descriptors_.clear();
  }
  return {};
}

void OptimiserNode::update_descriptors(const std::vector<estimation::FrameFeature>& features) {
  const auto& map = odometry_->map();
  for (const auto& f : features) {
    if (!f.has_descriptor) continue;
    auto it = descriptors_.find(f.feature_id);
    const bool mapped = map.count(f.feature_id) > 0;
    if (it == descriptors_.end()) {
      descriptors_[f.feature_id] = {f.descriptor, frames_};
    } else {
      it->second.last_frame = frames_;
      if (!mapped) it->second.bytes = f.descriptor;  // frozen once mapped
    }
  }
  for (auto it = descriptors_.begin(); it != descriptors_.end();) {
    const bool keep = map.count(it->first) > 0 || frames_ - it->second.last_frame <= kDescriptorKeepFrames;
    it = keep ? std::next(it) : descriptors_.erase(it);
  }
}

msg::MapPoint OptimiserNode::to_msg_point(const estimation::OdometryMapPoint& mp) const {
  msg::MapPoint p;
  p.id(map_point_id(mp.feature_id));
  const Eigen::Vector3d x = anchor_.T_world_odom() * mp.p_world;
  p.p_world().x(x.x());
  p.p_world().y(x.y());
  p.p_world().z(x.z());
  p.sigma_m(static_cast<float>(mp.sigma_m));
  p.num_observations(mp.inliers + mp.outliers);
  p.from_lidar(mp.from_lidar);
  if (auto it = descriptors_.find(mp.feature_id); it != descriptors_.end())
    p.descriptor().assign(it->second.bytes.begin(), it->second.bytes.end());
  return p;
}

std::vector<msg::MapPoint> OptimiserNode::map_snapshot() const {
  std::vector<msg::MapPoint> out;
  if (!odometry_) return out;
  out.reserve(odometry_->map().size());
  for (const auto& [id, mp] : odometry_->map()) out.push_back(to_msg_point(mp));
  std::sort(out.begin(), out.end(), [](const msg::MapPoint& a, const msg::MapPoint& b) { return a.id() < b.id(); });
  return out;
}

std::optional<msg::MapPoints> OptimiserNode::map_update(TimeNs stamp) {
  const std::uint64_t version = map_version_offset_ + odom_map_version_;
  if (version == last_published_version_) return std::nullopt;
  std::vector<msg::MapPoint> now = map_snapshot();
  msg::MapPoints m;
  m.stamp_ns(stamp);
  m.map_version(version);
  const bool full = need_full_snapshot_ || version - last_full_version_ >= options_.map_snapshot_every;
  m.full_snapshot(full);
  std::unordered_map<std::uint64_t, msg::MapPoint> next;
  next.reserve(now.size());
  if (full) {
    for (const auto& p : now) next.emplace(p.id(), p);
    m.points(std::move(now));
    need_full_snapshot_ = false;
    last_full_version_ = version;
    bump("map_snapshots");
  } else {
    for (auto& p : now) {
      auto it = published_.find(p.id());
      if (it == published_.end() || !(it->second == p)) m.points().push_back(p);
      next.emplace(p.id(), std::move(p));
    }
    for (const auto& [id, p] : published_)
      if (!next.count(id)) m.removed_ids().push_back(id);
    std::sort(m.removed_ids().begin(), m.removed_ids().end());
    bump("map_deltas");
  }
  published_ = std::move(next);
  last_published_version_ = version;
  set_gauge("map_points", published_.size());
  return m;
}

void OptimiserNode::resume(ResumeState s) {
  assert(!last_stamp_ && "resume() before the first frame only");
  resume_pending_ = std::move(s);
}

void OptimiserNode::start_resumed(TimeNs stamp, std::uint64_t frame_seq) {
  const ResumeState s = std::move(*resume_pending_);
  resume_pending_.reset();
  const double gap_s = ns_to_s(stamp - s.last_stamp_ns);
  if (std::abs(gap_s) > options_.resume_max_gap_s) {
    bump("resume_rejected");
    sink_.warn(fmt::format("saved state (last pose: frame {}, exposure {} ns) not continued: the first frame {} "
                           "(exposure {} ns) is {:.3f} s {} it, more than resume_max_gap_s {:.3f} s (another run's "
                           "data); a new trajectory starts",
                           s.last_frame_seq, s.last_stamp_ns, frame_seq, stamp, std::abs(gap_s),
                           gap_s >= 0 ? "after" : "before", options_.resume_max_gap_s));
    return;
  }
  bump("resumed");
  last_stamp_ = s.last_stamp_ns;
  skip_until_stamp_ = s.last_stamp_ns;
  last_frame_seq_ = s.last_frame_seq;
  anchor_.resume(s.T_world_rig, s.recent_covariance, s.recent);
  map_version_offset_ = s.map_version;
  last_published_version_ = s.map_version;
  last_full_version_ = s.map_version;
  last_pose_version_ = s.map_version;
  need_full_snapshot_ = true;
  next_keyframe_id_ = s.next_keyframe_id;
  state_ = s.state;
  sink_.warn(fmt::format("continuing the trajectory of a previous process (last pose: frame {}, exposure {} ns, {}, "
                         "map_version {}): frames up to it are skipped, the new map is anchored at the prediction",
                         s.last_frame_seq, s.last_stamp_ns, state_name(s.state), s.map_version));
}

std::optional<OptimiserOutput> OptimiserNode::on_selected(const msg::SelectedFeatures& m) {
  const std::string topic = topics::kSelectedFeatures;
  const TimeNs stamp = m.trace().exposure_ns();
  bump("frames_in");
  if (!odometry_) {
    bump("no_calibration");
    sink_.warn(fmt::format("{}: frame {} (exposure {} ns): no calibration yet; frame dropped", topic,
                           m.trace().frame_seq(), stamp));
    return std::nullopt;
  }
  if (resume_pending_) start_resumed(stamp, m.trace().frame_seq());
  if (skip_until_stamp_ && stamp <= *skip_until_stamp_) {
    bump("frames_already_posed");  // by the predecessor (e.g. the transient-local history): not again
    return std::nullopt;
  }
  skip_until_stamp_.reset();
  if (last_stamp_ && stamp <= *last_stamp_) {
    const bool dup = stamp == *last_stamp_;
    bump(dup ? "duplicate_stamps" : "out_of_order_stamps");
    sink_.warn(fmt::format("{}: frame {}: trace.exposure_ns {} ns is {} the previous frame's {} ns; frame dropped",
                           topic, m.trace().frame_seq(), stamp, dup ? "equal to" : "before", *last_stamp_));
    return std::nullopt;
  }
  last_stamp_ = stamp;
  ++frames_;

  // ---- SelectedFeatures -> OdometryFrame, dropping what cannot be used.
  const std::size_t num_cameras = T_rig_cam_.size();
  estimation::OdometryFrame frame;
  frame.stamp = stamp;
  frame.features.reserve(m.observations().size());
  std::vector<std::size_t> used;  // index into m.observations() per frame feature
  used.reserve(m.observations().size());
  std::unordered_set<std::uint64_t> ids;
  std::vector<std::string> problems;
  std::size_t rejected = 0;
  auto reject = [&](const msg::Observation& o, const char* counter, const std::string& why) {
    bump(counter);
    ++rejected;
    if (problems.size() < kMaxProblemsPerWarning) problems.push_back(fmt::format("feature {:#x}: {}", o.feature_id(), why));
  };
  for (std::size_t i = 0; i < m.observations().size(); ++i) {
    const msg::Observation& o = m.observations()[i];
    if (o.camera_index() >= num_cameras) {
      reject(o, "rejected_unknown_camera", fmt::format("camera_index {} is not in the rig ({} cameras)",
                                                        o.camera_index(), num_cameras));
      continue;
    }
    const Eigen::Vector3d b(o.bearing_cam()[0], o.bearing_cam()[1], o.bearing_cam()[2]);
    if (!b.allFinite()) {
      reject(o, "rejected_nan_bearing", "bearing_cam is not finite");
      continue;
    }
    if (std::abs(b.norm() - 1.0) > kMaxBearingNormError) {
      reject(o, "rejected_non_unit_bearing", fmt::format("bearing_cam norm {:.6f} is not 1", b.norm()));
      continue;
    }
    const bool has_depth = o.depth_status() == msg::DEPTH_OK;
    if (has_depth && !(std::isfinite(o.range_m()) && o.range_m() > 0.0f && std::isfinite(o.range_sigma_m()) &&
                       o.range_sigma_m() > 0.0f)) {
      reject(o, "rejected_bad_depth",
             fmt::format("DEPTH_OK with range_m {} and range_sigma_m {} (need finite values > 0)", o.range_m(),
                         o.range_sigma_m()));
      continue;
    }
    if (!ids.insert(o.feature_id()).second) {
      reject(o, "rejected_duplicate_feature", "feature_id appears twice in the frame");
      continue;
    }
    estimation::FrameFeature f;
    f.feature_id = o.feature_id();
    f.camera_index = o.camera_index();
    f.bearing_cam = b;
    if (has_depth) {
      f.range_m = static_cast<double>(o.range_m());
      f.range_sigma_m = static_cast<double>(o.range_sigma_m());
    }
    if (o.descriptor().size() == 32) {
      f.has_descriptor = true;
      std::copy(o.descriptor().begin(), o.descriptor().end(), f.descriptor.begin());
    } else if (!o.descriptor().empty()) {
      bump("ignored_descriptors");  // the observation is kept, without a descriptor
    }
    frame.features.push_back(f);
    used.push_back(i);
  }
  bump("observations_in", m.observations().size());
  if (rejected > 0) {
    std::string list;
    for (const auto& p : problems) list += (list.empty() ? "" : "; ") + p;
    if (rejected > problems.size()) list += fmt::format("; and {} more", rejected - problems.size());
    sink_.warn(fmt::format("{}: frame {} (exposure {} ns): {} of {} observations dropped: {}", topic,
                           m.trace().frame_seq(), stamp, rejected, m.observations().size(), list));
  }

  // ---- The odometry.
  const auto t0 = std::chrono::steady_clock::now();
  auto res = odometry_->process(frame);
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0).count();
  set_gauge("last_optimise_us", static_cast<std::uint64_t>(us));
  bump("optimise_us_total", static_cast<std::uint64_t>(us));

  estimation::OdometryOutput out;
  if (res) {
    out = std::move(*res);
    if (out.ranges_beyond_max > 0) bump("ranges_beyond_max", out.ranges_beyond_max);
    if (out.extrinsics_refined) report_extrinsics(stamp);
  } else {
    // Never stop publishing: hold the last pose, state LOST.
    bump("odometry_errors");
    sink_.warn(fmt::format("{}: frame {} (exposure {} ns): odometry failed: {}; last pose held", topic,
                           m.trace().frame_seq(), stamp, res.message()));
    out.stamp = stamp;
    out.status = estimation::TrackingStatus::lost;
    out.metric = state_ != msg::TRACKING_UP_TO_SCALE;
    out.message = res.message();
    out.T_world_rig = anchor_.last_T_odom_rig();
    out.map_version = odom_map_version_;
  }
  odom_map_version_ = out.map_version;
  update_descriptors(frame.features);

  OptimiserOutput o;
  const msg::TrackingState odometry_state = to_msg_state(out.status, out.metric);
  // The new odometry reports its world = its rig now (identity) until and
  // at its initialising frame: after a restart that frame is anchored at the prediction.
  if (res)
    anchor_.anchor(stamp, out.T_world_rig, out.status == estimation::TrackingStatus::initialising, options_.odometry);
  // Row-major; symmetrised ((C + C^T) / 2: the solver's inverse is symmetric only to rounding),
  // plus the anchor's uncertainty (zero before a map restart).
  const Eigen::Isometry3d T_world_rig_now = anchor_.T_world_odom() * out.T_world_rig;
  estimation::Matrix6d covariance = 0.5 * (out.covariance + out.covariance.transpose());
  if (anchor_.anchored()) covariance += anchor_.covariance(T_world_rig_now);
  msg::TrackingState state = odometry_state;
  double sigma_m = 0, sigma_rad = 0;
  if (anchor_.anchored() && tracking(state) &&
      estimation::beyond_noise_gates(covariance, options_.odometry, &sigma_m, &sigma_rad)) {
    // As the odometry does on a map it re-initialised at an extrapolation (apply_reanchor).
    state = msg::TRACKING_DEGRADED;
    const std::string why = fmt::format(
        "on a map anchored at a prediction after a restart: global pose uncertain (sigma {:.2f} m / {:.1f} deg)",
        sigma_m, sigma_rad * 180.0 / M_PI);
    out.message = out.message.empty() ? why : out.message + "; " + why;
  }
  const Eigen::Isometry3d T_world_rig =
      anchor_.publish(stamp, out.T_world_rig, odometry_state != msg::TRACKING_INITIALISING, covariance);

  // TrackingFeedback.
  msg::Trace trace = m.trace();
  msg::add_stage(trace, options_.stage);
  o.feedback.trace(trace);
  o.feedback.inlier_ids(out.inlier_ids);
  o.feedback.outlier_ids(out.outlier_ids);
  for (const auto& c : out.cameras) {
    msg::CameraResidual r;
    r.camera_index(c.camera_index);
    r.inliers(c.inliers);
    r.outliers(c.outliers);
    r.rms_residual_rad(static_cast<float>(c.rms_residual_rad));
    o.feedback.cameras().push_back(r);
  }

  // RigPose.
  const std::uint64_t version = map_version_offset_ + out.map_version;
  o.pose.trace(trace);
  o.pose.T_world_rig(msg::to_msg(T_world_rig));
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) o.pose.covariance()[6 * r + c] = covariance(r, c);
  o.pose.state(state);
  o.pose.num_observations(static_cast<std::uint32_t>(out.num_observations));
  o.pose.num_inliers(static_cast<std::uint32_t>(out.num_inliers));
  o.pose.is_keyframe(out.is_keyframe);
  o.pose.map_version(version);
  last_pose_version_ = version;
  last_frame_seq_ = m.trace().frame_seq();

  // Keyframe.
  if (out.is_keyframe) {
    msg::Keyframe k;
    k.trace(trace);
    k.keyframe_id(next_keyframe_id_++);
    k.T_world_rig(o.pose.T_world_rig());
    const auto& map = odometry_->map();
    for (std::size_t j = 0; j < frame.features.size(); ++j) {
      const msg::Observation& in = m.observations()[used[j]];
      msg::KeyframeObservation ko;
      ko.camera_index(in.camera_index());
      ko.feature_id(in.feature_id());
      ko.map_point_id(map.count(in.feature_id()) ? map_point_id(in.feature_id()) : 0);
      ko.bearing_cam(in.bearing_cam());
      k.observations().push_back(ko);
    }
    o.keyframe = std::move(k);
    bump("keyframes");
  }

  // MapPoints.
  o.map_points = map_update(stamp);

  // State changes (the recovery is reported, the trajectory stays continuous).
  if (state == msg::TRACKING_LOST) bump("lost_frames");
  if (state == msg::TRACKING_DEGRADED) bump("degraded_frames");
  if (!state_ || *state_ != state) {
    o.state_changed = true;
    o.note = fmt::format("frame {} (exposure {} ns): tracking {} -> {}{}{}", m.trace().frame_seq(), stamp,
                         state_ ? state_name(*state_) : "(start)", state_name(state), out.message.empty() ? "" : ": ",
                         out.message);
    bump("state_changes");
    if (state == msg::TRACKING_LOST) {
      lost_since_frame_ = frames_;
      sink_.warn(std::string(topics::kRigPose) + ": " + o.note);
    } else if (state_ == msg::TRACKING_LOST && (tracking(state) || state == msg::TRACKING_DEGRADED)) {
      bump("recoveries");  // degraded: e.g. re-initialised at an extrapolated pose (the message says)
      o.note += fmt::format(" after {} lost frames", frames_ - lost_since_frame_);
      if (state == msg::TRACKING_DEGRADED) sink_.warn(std::string(topics::kRigPose) + ": " + o.note);
    } else if (state == msg::TRACKING_DEGRADED) {
      sink_.warn(std::string(topics::kRigPose) + ": " + o.note);  // a pose the guard could not confirm
    } else if (state == msg::TRACKING_INITIALISING && !out.message.empty()) {
      sink_.warn(std::string(topics::kRigPose) + ": " + o.note);
    }
    state_ = state;
  }
  if (tracking(state)) bump("frames_tracked");
  bump("frames_out");
  return o;
}

std::optional<ResumeState> OptimiserNode::resume_state() const {
  if (!last_stamp_ || !state_ || skip_until_stamp_) return std::nullopt;
  ResumeState s;
  s.last_stamp_ns = *last_stamp_;
  s.last_frame_seq = last_frame_seq_;
  s.state = *state_;
  s.map_version = last_pose_version_;
  s.next_keyframe_id = next_keyframe_id_;
  s.T_world_rig = anchor_.last_T_world_rig();
  s.recent_covariance = anchor_.last_covariance();
  const auto& recent = anchor_.recent();
  if (recent.prev()) s.recent.push_back(*recent.prev());
  if (recent.last()) s.recent.push_back(*recent.last());
  return s;
}

// Counted on every change; said on the first and then at most every
// kExtrinsicsReportInterval of data (the values settle slowly).
void OptimiserNode::report_extrinsics(TimeNs stamp) {
  constexpr TimeNs kExtrinsicsReportInterval = 30'000'000'000;
  bump("extrinsics_updates");
  const estimation::ExtrinsicsRefiner& r = odometry_->extrinsics_refiner();
  std::uint64_t applied = 0;
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c) applied += r.applied(c);
  set_gauge("extrinsics_refined_cameras", applied);
  if (last_extrinsics_report_ && stamp - *last_extrinsics_report_ < kExtrinsicsReportInterval) return;
  last_extrinsics_report_ = stamp;
  sink_.warn(fmt::format("extrinsics refinement (camera rotations in the rig, against the calibration): {}",
                         r.summary()));
}

}  // namespace omnislam::optimiser
