#include "services/live_bridge/live_converter.hpp"

#include <algorithm>
#include <cstdlib>

#include "common/msg/cdr.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/transport/topic_registry.hpp"
#include "common/transport/topics.hpp"
#include "services/live_bridge/thumbnail.hpp"

namespace omnislam::live {

std::vector<LiveChannel> fixed_live_channels(bool with_ground_truth) {
  std::vector<LiveChannel> c = {{"live/pose", kPoseInFrame},         {"live/trajectory", kPosesInFrame},
                                {"live/tf", kFrameTransform},         {"live/tf/cameras", kFrameTransforms},
                                {"live/scene", kSceneUpdate},         {"live/map", kPointCloud},
                                {"live/health", kLiveHealth}};
  if (with_ground_truth) c.push_back({"live/ground_truth", kPosesInFrame});
  return c;
}

const char* live_schema(const std::string& topic) {
  for (const auto& c : fixed_live_channels(true))
    if (c.topic == topic) return c.schema;
  const std::string prefix = "live/cam/";
  if (topic.rfind(prefix, 0) != 0) return nullptr;
  const std::size_t i = std::strtoul(topic.c_str() + prefix.size(), nullptr, 10);
  for (const auto& c : camera_live_channels(i))
    if (c.topic == topic) return c.schema;
  return nullptr;
}

bool converted_topic(const std::string& topic) {
  return topic == topics::kRigCalibration || topic == topics::kRigPose || topic == topics::kMapPoints ||
         topic == topics::kSelectedFeatures || topic == topics::kHealth;
}

std::optional<std::size_t> image_camera(const std::string& topic) {
  if (!topics::topic_matches("omnislam/cam/<i>/image", topic)) return std::nullopt;
  return static_cast<std::size_t>(std::strtoul(topic.c_str() + std::string("omnislam/cam/").size(), nullptr, 10));
}

void LiveConverter::set_ground_truth(eval::Trajectory reference, std::size_t max_poses) {
  gt_ = std::make_unique<eval::Trajectory>(std::move(reference));
  alignment_.emplace(*gt_);
  gt_max_poses_ = std::max<std::size_t>(max_poses, 2);
  pose_error_m_.reset();
}

std::vector<LiveChannel> camera_live_channels(std::size_t i) {
  const std::string base = "live/cam/" + std::to_string(i);
  return {{base + "/image", kCompressedImage}, {base + "/features", kImageAnnotations}};
}

std::vector<LiveMessage> LiveConverter::on_pose(const msg::RigPose& p) {
  if (poses_ > 0 && p.trace().frame_seq() < last_frame_seq_) {
    trajectory_ = Trajectory(), trajectory_dirty_ = true;
    if (alignment_) alignment_->reset(), pose_error_m_.reset();
  }
  last_frame_seq_ = p.trace().frame_seq();
  ++poses_;
  trajectory_.add(p);
  if (!has_usable_pose(p)) return {};
  trajectory_dirty_ = true;
  std::vector<LiveMessage> out = {
      {"live/pose", pose_in_frame(p, o_.world_frame)},
      {"live/tf", frame_transform(p.trace().exposure_ns(), o_.world_frame, o_.rig_frame, p.T_world_rig())}};
  const bool tracked = p.state() == msg::TRACKING_METRIC || p.state() == msg::TRACKING_RELOCALISED;
  if (alignment_ && tracked) {
    const bool was_aligned = alignment_->T_est_ref().has_value();
    auto T = msg::from_msg(p.T_world_rig(), "omnislam/rig/pose");
    if (T)
      if (auto e = alignment_->add(p.trace().exposure_ns(), *T)) pose_error_m_ = e;
    if (!was_aligned && alignment_->T_est_ref()) {
      // The whole reference in the estimate's world, at most gt_max_poses_ of it (evenly).
      const auto& ref = gt_->poses;
      const std::size_t step = (ref.size() + gt_max_poses_ - 1) / gt_max_poses_;
      std::vector<msg::Transform> poses;
      for (std::size_t i = 0; i < ref.size(); i += step) {
        poses.push_back(msg::to_msg(*alignment_->T_est_ref() * ref[i].T_world_body));
      }
      out.push_back({"live/ground_truth", poses_in_frame(p.trace().exposure_ns(), o_.world_frame, poses)});
    }
  }
  return out;
}

double LiveConverter::scale_for(std::uint32_t width) const {
  if (o_.thumbnail_width == 0 || width <= o_.thumbnail_width) return 1.0;
  return 1.0 / ((width + o_.thumbnail_width - 1) / o_.thumbnail_width);
}

std::vector<LiveMessage> LiveConverter::on_calibration(const msg::RigCalibration& c) {
  const auto& cams = c.cameras();
  for (std::size_t i = 0; i < cams.size(); ++i) {
    if (i == cameras_.size()) cameras_.push_back(Camera{cams[i].name().to_string(), 1.0});
    cameras_[i].scale = scale_for(cams[i].width());
  }
  return {{"live/tf/cameras", camera_transforms(c, o_.rig_frame)}, {"live/scene", camera_scene(c)}};
}

std::vector<LiveMessage> LiveConverter::on_selected(const msg::SelectedFeatures& s) {
  std::vector<LiveMessage> out;
  for (std::size_t i = 0; i < cameras_.size(); ++i)
    out.push_back({camera_live_channels(i)[1].topic,
                   image_annotations(s, static_cast<std::uint32_t>(i), cameras_[i].scale)});
  return out;
}

std::vector<LiveMessage> LiveConverter::on_health(const msg::Health& h) { return {{"live/health", health_json(h)}}; }

void LiveConverter::on_map(const msg::MapPoints& m) {
  map_.apply(m);
  map_dirty_ = true;
}

Result<std::vector<LiveMessage>> LiveConverter::convert(const std::string& topic, const std::string& type,
                                                        std::span<const std::uint8_t> cdr) {
  // Decoded and handed on; a message that does not decode changes nothing.
  auto as = [&](auto tag, auto&& handle) -> Result<std::vector<LiveMessage>> {
    using M = typename decltype(tag)::type;
    auto m = msg::decode<M>(cdr, topic);
    if (!m) return m.error();
    return handle(*m);
  };
  if (type == msg::type_name_v<msg::RigPose>)
    return as(std::type_identity<msg::RigPose>{}, [&](const msg::RigPose& m) { return on_pose(m); });
  if (type == msg::type_name_v<msg::RigCalibration>)
    return as(std::type_identity<msg::RigCalibration>{}, [&](const msg::RigCalibration& m) { return on_calibration(m); });
  if (type == msg::type_name_v<msg::SelectedFeatures>)
    return as(std::type_identity<msg::SelectedFeatures>{}, [&](const msg::SelectedFeatures& m) { return on_selected(m); });
  if (type == msg::type_name_v<msg::Health>)
    return as(std::type_identity<msg::Health>{}, [&](const msg::Health& m) { return on_health(m); });
  if (type == msg::type_name_v<msg::MapPoints>)
    return as(std::type_identity<msg::MapPoints>{}, [&](const msg::MapPoints& m) {
      on_map(m);
      return std::vector<LiveMessage>{};
    });
  return std::vector<LiveMessage>{};
}

Result<LiveConverter::EncodedThumbnail> LiveConverter::thumbnail_of(std::size_t camera, const std::string& camera_name,
                                                                     const msg::Image& image, std::uint32_t max_width) {
  auto t = make_thumbnail(image, max_width);
  if (!t) return t.error();
  return EncodedThumbnail{{camera_live_channels(camera)[0].topic,
                           compressed_image(image.trace().exposure_ns(), camera_name, t->format, t->data)},
                          t->scale};
}

void LiveConverter::set_scale(std::size_t camera, double scale) {
  if (camera < cameras_.size()) cameras_[camera].scale = scale;
}

Result<LiveMessage> LiveConverter::thumbnail(std::size_t camera, const msg::Image& image) {
  if (camera >= cameras_.size())
    return fail("camera " + std::to_string(camera) + ": no calibration names it (" + std::to_string(cameras_.size()) +
                " cameras known)");
  auto t = thumbnail_of(camera, cameras_[camera].name, image, o_.thumbnail_width);
  if (!t) return t.error();
  set_scale(camera, t->scale);
  return std::move(t->message);
}

std::vector<LiveMessage> LiveConverter::aggregates() {
  std::vector<LiveMessage> out;
  if (trajectory_dirty_) out.push_back({"live/trajectory", trajectory_.poses_in_frame(o_.world_frame)});
  if (map_dirty_) out.push_back({"live/map", map_.point_cloud(o_.world_frame)});
  trajectory_dirty_ = map_dirty_ = false;
  return out;
}

}  // namespace omnislam::live
