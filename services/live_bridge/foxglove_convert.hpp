// omnislam messages -> Foxglove's own schemas (https://docs.foxglove.dev,
// "Message schemas"; field names exactly as there), JSON-encoded: channels
// with encoding "json" and a "jsonschema" schema, which Foxglove decodes
// natively (no schema compiler, no descriptor set); bytes fields are base64
// strings as Foxglove's JSON encoding of its schemas prescribes.
//
// Frames: "world" (the map frame of RigPose), "rig", and one per camera
// (RigCalibration.cameras[i].name, the optical frame). Time: {sec, nsec}.
// No DDS here: the bridge (bridge.cpp) and the unit tests use the same code.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/core/result.hpp"
#include "common/msg/map_state.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::live {

inline constexpr const char* kPoseInFrame = "foxglove.PoseInFrame";
inline constexpr const char* kPosesInFrame = "foxglove.PosesInFrame";
inline constexpr const char* kFrameTransform = "foxglove.FrameTransform";
inline constexpr const char* kFrameTransforms = "foxglove.FrameTransforms";
inline constexpr const char* kPointCloud = "foxglove.PointCloud";
inline constexpr const char* kImageAnnotations = "foxglove.ImageAnnotations";
inline constexpr const char* kCompressedImage = "foxglove.CompressedImage";
inline constexpr const char* kSceneUpdate = "foxglove.SceneUpdate";
/// Our own JSON channels for the web page (not Foxglove schemas).
inline constexpr const char* kLiveHealth = "omnislam.live.Health";
inline constexpr const char* kLiveStats = "omnislam.live.Stats";

/// The JSON Schema text advertised for `schema_name` (one of the names above):
/// every field this bridge sends, with its type. Empty for an unknown name.
std::string json_schema(std::string_view schema_name);

/// Standard base64 (RFC 4648, with padding).
std::string base64(std::span<const std::uint8_t> bytes);

/// {"sec": s, "nsec": n} with 0 <= nsec < 1e9 (stamps before 1970 clamp to 0).
nlohmann::json time_json(std::int64_t stamp_ns);
/// foxglove.Pose {"position": {x,y,z}, "orientation": {x,y,z,w}} of T.
nlohmann::json pose_json(const msg::Transform& T);

/// Poses that carry a usable position (the trajectory and the 3D view draw
/// them): every state but TRACKING_INITIALISING and TRACKING_LOST.
bool has_usable_pose(const msg::RigPose& pose);

/// foxglove.PoseInFrame of T_world_rig, frame_id `world_frame`, stamp = exposure.
std::string pose_in_frame(const msg::RigPose& pose, const std::string& world_frame);
/// foxglove.FrameTransform parent <- child (T = T_parent_child).
std::string frame_transform(std::int64_t stamp_ns, const std::string& parent, const std::string& child,
                            const msg::Transform& T_parent_child);
/// foxglove.FrameTransforms: rig <- camera (T_rig_cam) for every camera of
/// the calibration, child frame = the camera's name.
std::string camera_transforms(const msg::RigCalibration& calibration, const std::string& rig_frame);

/// foxglove.SceneUpdate drawing the rig's cameras: per camera an entity in
/// the camera's frame (frame_locked: it follows live/tf and live/tf/cameras)
/// with an arrow along the optical axis (+z) and its name; the entities of
/// an earlier calibration are deleted.
std::string camera_scene(const msg::RigCalibration& calibration);

/// foxglove.PosesInFrame of `poses` (T_world_body) in `world_frame`, stamp `stamp_ns`.
std::string poses_in_frame(std::int64_t stamp_ns, const std::string& world_frame,
                           const std::vector<msg::Transform>& poses);

/// The rig's path: every usable pose, in order. Beyond `max_poses` every
/// second pose is dropped (the path keeps its shape, the message stays bounded).
class Trajectory {
 public:
  explicit Trajectory(std::size_t max_poses = 20000) : max_poses_(max_poses < 2 ? 2 : max_poses) {}
  void add(const msg::RigPose& pose);
  std::size_t size() const { return poses_.size(); }
  /// foxglove.PosesInFrame, stamp = the newest pose's exposure.
  std::string poses_in_frame(const std::string& world_frame) const;

 private:
  std::size_t max_poses_;
  std::int64_t last_stamp_ns_ = 0;
  std::vector<msg::Transform> poses_;
};

/// The map as MapPoints snapshots and deltas describe it (msg::MapState).
class MapCloud {
 public:
  /// A full snapshot replaces the map; a delta updates/adds `points` and
  /// removes `removed_ids`.
  void apply(const msg::MapPoints& m) { map_.apply(m); }
  std::size_t size() const { return map_.size(); }
  std::uint64_t version() const { return map_.version(); }
  /// foxglove.PointCloud in `world_frame`, identity pose, point_stride 16:
  /// x, y, z (FLOAT32, offsets 0, 4, 8) and from_lidar (FLOAT32 1 or 0, offset 12).
  std::string point_cloud(const std::string& world_frame) const;

 private:
  msg::MapState map_;
};

/// Colours of the feature overlays (RGBA 0..1), by depth source.
struct DepthColours {
  static constexpr double kLidar[4] = {0.1, 0.85, 0.2, 1.0};    ///< depth_status DEPTH_OK: LiDAR depth
  static constexpr double kNoDepth[4] = {1.0, 0.55, 0.0, 1.0};  ///< any other status: bearing only
};

/// foxglove.ImageAnnotations for camera `camera_index`: one POINTS annotation
/// with the camera's selected observations, coloured by depth source
/// (DepthColours), at pixel (u + 0.5, v + 0.5) * scale (Foxglove's (0, 0) is
/// the top-left corner of the top-left pixel; ours its centre; `scale` maps
/// to a thumbnail). Zero observations: an annotation with no points.
std::string image_annotations(const msg::SelectedFeatures& selected, std::uint32_t camera_index, double scale);

/// foxglove.CompressedImage.
std::string compressed_image(std::int64_t stamp_ns, const std::string& frame_id, const std::string& format,
                             std::span<const std::uint8_t> data);

/// omnislam.live.Health: the Health message as JSON (state and counters by name).
std::string health_json(const msg::Health& h);

}  // namespace omnislam::live
