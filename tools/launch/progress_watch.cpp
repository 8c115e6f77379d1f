#include "tools/launch/progress_watch.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "common/core/time.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/enum_names.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::launch {

Result<std::unique_ptr<ProgressWatch>> ProgressWatch::create(transport::Participant& participant,
                                                             std::uint64_t total_frames,
                                                             std::optional<eval::Trajectory> ground_truth) {
  std::unique_ptr<ProgressWatch> w(new ProgressWatch());
  w->total_ = total_frames;
  w->gt_ = std::move(ground_truth);
  if (w->gt_ && !w->gt_->poses.empty()) w->alignment_.emplace(*w->gt_);
  auto* self = w.get();
  typename transport::Subscriber<msg::RigPose>::Options o;
  o.queue_capacity = 1;
  o.on_message = [self](msg::RigPose&& p) { self->on_pose(std::move(p)); };
  auto sub = transport::Subscriber<msg::RigPose>::create(participant, topics::kRigPose, "state", o);
  if (!sub) return sub.error();
  w->sub_ = std::move(*sub);
  return w;
}

void ProgressWatch::on_pose(msg::RigPose&& p) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (poses_ == 0) first_ns_ = steady_now_ns();
  ++poses_;
  if (alignment_) {
    auto T = msg::from_msg(p.T_world_rig(), topics::kRigPose);
    const bool tracking = p.state() == msg::TRACKING_METRIC || p.state() == msg::TRACKING_RELOCALISED;
    if (T && tracking)
      if (auto e = alignment_->add(p.trace().exposure_ns(), *T)) error_m_ = e;
  }
  last_ = std::move(p);
}

std::uint64_t ProgressWatch::poses() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return poses_;
}

std::string ProgressWatch::line() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!last_) return {};
  const std::int64_t now = steady_now_ns();
  const double dt = ns_to_s(now - (last_line_ns_ ? last_line_ns_ : first_ns_));
  const double rate = dt > 0 ? static_cast<double>(poses_ - last_line_poses_) / dt : 0.0;
  last_line_ns_ = now;
  last_line_poses_ = poses_;
  std::string s = total_ > 0 ? fmt::format("progress: {}/{} frames ({:.0f} %)", poses_, total_, 100.0 * poses_ / total_)
                             : fmt::format("progress: {} frames", poses_);
  s += fmt::format(", {:.1f} frames/s, {}, {} inliers", rate, msg::name(last_->state()), last_->num_inliers());
  if (last_->state() == msg::TRACKING_UP_TO_SCALE) s += ", pose error n/a (up to scale)";
  else if (error_m_) s += fmt::format(", pose error {:.3f} m (start-aligned)", *error_m_);
  return s;
}

std::uint64_t ProgressWatch::count_frames(const std::string& dataset) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(dataset, ec)) {
    std::ifstream in(fs::path(dataset) / "mav0" / "cam0" / "data.csv");
    std::uint64_t n = 0;
    for (std::string line; std::getline(in, line);)
      if (!line.empty() && line[0] != '#') ++n;
    return n;
  }
  if (fs::is_regular_file(dataset, ec)) {
    auto r = mcap::Reader::open(dataset);
    if (!r || !(*r)->has_summary() || !(*r)->statistics()) return 0;
    const auto& st = *(*r)->statistics();
    for (const auto& [id, ch] : (*r)->channels())
      if (ch.topic == topics::camera_image(0)) {
        auto it = st.channel_message_counts.find(id);
        return it == st.channel_message_counts.end() ? 0 : it->second;
      }
  }
  return 0;
}

std::string ProgressWatch::default_ground_truth(const std::string& dataset) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p = fs::path(dataset) / "groundtruth_tum.txt";
  return fs::is_regular_file(p, ec) ? p.string() : std::string();
}

}  // namespace omnislam::launch
