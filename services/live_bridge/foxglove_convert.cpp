#include "services/live_bridge/foxglove_convert.hpp"

#include <cmath>
#include <cstring>

#include "common/msg/enum_names.hpp"

namespace omnislam::live {

using nlohmann::json;

namespace {

json obj(std::initializer_list<std::pair<const char*, json>> fields) {
  json o = json::object();
  for (const auto& [k, v] : fields) o[k] = v;
  return o;
}
json num() { return obj({{"type", "number"}}); }
json integer() { return obj({{"type", "integer"}}); }
json str() { return obj({{"type", "string"}}); }
json bytes() { return obj({{"type", "string"}, {"contentEncoding", "base64"}}); }
json array_of(json items) { return obj({{"type", "array"}, {"items", std::move(items)}}); }
json object_of(json properties, const std::string& title = {}) {
  json o = obj({{"type", "object"}, {"properties", std::move(properties)}});
  if (!title.empty()) o["title"] = title;
  return o;
}
json time_schema() { return object_of({{"sec", integer()}, {"nsec", integer()}}, "time"); }
json vector3_schema() { return object_of({{"x", num()}, {"y", num()}, {"z", num()}}, "foxglove.Vector3"); }
json quaternion_schema() {
  return object_of({{"x", num()}, {"y", num()}, {"z", num()}, {"w", num()}}, "foxglove.Quaternion");
}
json pose_schema() {
  return object_of({{"position", vector3_schema()}, {"orientation", quaternion_schema()}}, "foxglove.Pose");
}
json color_schema() { return object_of({{"r", num()}, {"g", num()}, {"b", num()}, {"a", num()}}, "foxglove.Color"); }
json point2_schema() { return object_of({{"x", num()}, {"y", num()}}, "foxglove.Point2"); }

json color(const double (&c)[4]) { return json{{"r", c[0]}, {"g", c[1]}, {"b", c[2]}, {"a", c[3]}}; }

}  // namespace

std::string json_schema(std::string_view name) {
  json s;
  if (name == kPoseInFrame) {
    s = object_of({{"timestamp", time_schema()}, {"frame_id", str()}, {"pose", pose_schema()}}, kPoseInFrame);
  } else if (name == kPosesInFrame) {
    s = object_of({{"timestamp", time_schema()}, {"frame_id", str()}, {"poses", array_of(pose_schema())}},
                  kPosesInFrame);
  } else if (name == kFrameTransform || name == kFrameTransforms) {
    json tf = object_of({{"timestamp", time_schema()},
                         {"parent_frame_id", str()},
                         {"child_frame_id", str()},
                         {"translation", vector3_schema()},
                         {"rotation", quaternion_schema()}},
                        kFrameTransform);
    s = name == kFrameTransform ? tf : object_of({{"transforms", array_of(tf)}}, kFrameTransforms);
  } else if (name == kPointCloud) {
    json field = object_of({{"name", str()}, {"offset", integer()}, {"type", integer()}}, "foxglove.PackedElementField");
    s = object_of({{"timestamp", time_schema()},
                   {"frame_id", str()},
                   {"pose", pose_schema()},
                   {"point_stride", integer()},
                   {"fields", array_of(field)},
                   {"data", bytes()}},
                  kPointCloud);
  } else if (name == kImageAnnotations) {
    json circle = object_of({{"timestamp", time_schema()},
                             {"position", point2_schema()},
                             {"diameter", num()},
                             {"thickness", num()},
                             {"fill_color", color_schema()},
                             {"outline_color", color_schema()}},
                            "foxglove.CircleAnnotation");
    json points = object_of({{"timestamp", time_schema()},
                             {"type", integer()},
                             {"points", array_of(point2_schema())},
                             {"outline_color", color_schema()},
                             {"outline_colors", array_of(color_schema())},
                             {"fill_color", color_schema()},
                             {"thickness", num()}},
                            "foxglove.PointsAnnotation");
    json text = object_of({{"timestamp", time_schema()},
                           {"position", point2_schema()},
                           {"text", str()},
                           {"font_size", num()},
                           {"text_color", color_schema()},
                           {"background_color", color_schema()}},
                          "foxglove.TextAnnotation");
    s = object_of({{"circles", array_of(circle)}, {"points", array_of(points)}, {"texts", array_of(text)}},
                  kImageAnnotations);
  } else if (name == kCompressedImage) {
    s = object_of({{"timestamp", time_schema()}, {"frame_id", str()}, {"data", bytes()}, {"format", str()}},
                  kCompressedImage);
  } else if (name == kSceneUpdate) {
    json any_object = obj({{"type", "object"}});
    json kv = object_of({{"key", str()}, {"value", str()}}, "foxglove.KeyValuePair");
    json arrow = object_of({{"pose", pose_schema()},
                            {"shaft_length", num()},
                            {"shaft_diameter", num()},
                            {"head_length", num()},
                            {"head_diameter", num()},
                            {"color", color_schema()}},
                           "foxglove.ArrowPrimitive");
    json text = object_of({{"pose", pose_schema()},
                           {"billboard", obj({{"type", "boolean"}})},
                           {"font_size", num()},
                           {"scale_invariant", obj({{"type", "boolean"}})},
                           {"color", color_schema()},
                           {"text", str()}},
                          "foxglove.TextPrimitive");
    json entity = object_of({{"timestamp", time_schema()},
                             {"frame_id", str()},
                             {"id", str()},
                             {"lifetime", object_of({{"sec", integer()}, {"nsec", integer()}}, "duration")},
                             {"frame_locked", obj({{"type", "boolean"}})},
                             {"metadata", array_of(kv)},
                             {"arrows", array_of(arrow)},
                             {"cubes", array_of(any_object)},
                             {"spheres", array_of(any_object)},
                             {"cylinders", array_of(any_object)},
                             {"lines", array_of(any_object)},
                             {"triangles", array_of(any_object)},
                             {"texts", array_of(text)},
                             {"models", array_of(any_object)}},
                            "foxglove.SceneEntity");
    json deletion = object_of({{"timestamp", time_schema()}, {"type", integer()}, {"id", str()}},
                              "foxglove.SceneEntityDeletion");
    s = object_of({{"deletions", array_of(deletion)}, {"entities", array_of(entity)}}, kSceneUpdate);
  } else if (name == kLiveHealth) {
    s = object_of({{"stamp_ns", integer()},
                   {"service", str()},
                   {"host", str()},
                   {"pid", integer()},
                   {"state", str()},
                   {"counters", obj({{"type", "object"}, {"additionalProperties", integer()}})},
                   {"last_error", str()},
                   {"last_error_ns", integer()}},
                  kLiveHealth);
  } else if (name == kLiveStats) {
    s = obj({{"type", "object"}, {"title", kLiveStats}});
  } else {
    return {};
  }
  s["$schema"] = "https://json-schema.org/draft/2020-12/schema";
  return s.dump();
}

std::string base64(std::span<const std::uint8_t> b) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((b.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 3 <= b.size(); i += 3) {
    const std::uint32_t v = (std::uint32_t{b[i]} << 16) | (std::uint32_t{b[i + 1]} << 8) | b[i + 2];
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(kAlphabet[(v >> 6) & 63]);
    out.push_back(kAlphabet[v & 63]);
  }
  if (const std::size_t rest = b.size() - i; rest > 0) {
    std::uint32_t v = std::uint32_t{b[i]} << 16;
    if (rest == 2) v |= std::uint32_t{b[i + 1]} << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(rest == 2 ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

json time_json(std::int64_t stamp_ns) {
  if (stamp_ns < 0) stamp_ns = 0;
  return json{{"sec", stamp_ns / 1000000000}, {"nsec", stamp_ns % 1000000000}};
}

json pose_json(const msg::Transform& T) {
  const auto& p = T.translation();
  const auto& q = T.rotation();
  return json{{"position", {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}},
              {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

bool has_usable_pose(const msg::RigPose& pose) {
  return pose.state() != msg::TRACKING_INITIALISING && pose.state() != msg::TRACKING_LOST;
}

std::string pose_in_frame(const msg::RigPose& pose, const std::string& world_frame) {
  return json{{"timestamp", time_json(pose.trace().exposure_ns())},
              {"frame_id", world_frame},
              {"pose", pose_json(pose.T_world_rig())}}
      .dump();
}

namespace {
json transform_json(std::int64_t stamp_ns, const std::string& parent, const std::string& child,
                    const msg::Transform& T) {
  const auto& p = T.translation();
  const auto& q = T.rotation();
  return json{{"timestamp", time_json(stamp_ns)},
              {"parent_frame_id", parent},
              {"child_frame_id", child},
              {"translation", {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}},
              {"rotation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}
}  // namespace

std::string frame_transform(std::int64_t stamp_ns, const std::string& parent, const std::string& child,
                            const msg::Transform& T) {
  return transform_json(stamp_ns, parent, child, T).dump();
}

std::string camera_transforms(const msg::RigCalibration& calibration, const std::string& rig_frame) {
  json list = json::array();
  for (const auto& c : calibration.cameras())
    list.push_back(transform_json(calibration.stamp_ns(), rig_frame, c.name().to_string(), c.T_rig_cam()));
  return json{{"transforms", std::move(list)}}.dump();
}

std::string camera_scene(const msg::RigCalibration& calibration) {
  const json stamp = time_json(calibration.stamp_ns());
  json entities = json::array();
  const double kArrowColour[4] = {1.0, 0.85, 0.1, 1.0}, kWhite[4] = {1, 1, 1, 1};
  // The arrow's +x onto the camera's optical axis +z: a rotation of -90 deg about y.
  const json along_z = {{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}}},
                        {"orientation", {{"x", 0.0}, {"y", -std::sqrt(0.5)}, {"z", 0.0}, {"w", std::sqrt(0.5)}}}};
  const json label_at = {{"position", {{"x", 0.0}, {"y", 0.0}, {"z", 0.25}}},
                         {"orientation", {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}}};
  for (const auto& c : calibration.cameras()) {
    const std::string name = c.name().to_string();
    entities.push_back({{"timestamp", stamp},
                        {"frame_id", name},
                        {"id", "camera/" + name},
                        {"lifetime", {{"sec", 0}, {"nsec", 0}}},
                        {"frame_locked", true},
                        {"metadata", json::array({{{"key", "model"}, {"value", c.model().to_string()}}})},
                        {"arrows",
                         json::array({{{"pose", along_z},
                                       {"shaft_length", 0.15},
                                       {"shaft_diameter", 0.01},
                                       {"head_length", 0.05},
                                       {"head_diameter", 0.03},
                                       {"color", color(kArrowColour)}}})},
                        {"cubes", json::array()},
                        {"spheres", json::array()},
                        {"cylinders", json::array()},
                        {"lines", json::array()},
                        {"triangles", json::array()},
                        {"texts", json::array({{{"pose", label_at},
                                                {"billboard", true},
                                                {"font_size", 12.0},
                                                {"scale_invariant", true},
                                                {"color", color(kWhite)},
                                                {"text", name}}})},
                        {"models", json::array()}});
  }
  constexpr int kAll = 1;  // foxglove.SceneEntityDeletionType ALL: what an earlier calibration drew
  return json{{"deletions", json::array({{{"timestamp", stamp}, {"type", kAll}, {"id", ""}}})},
              {"entities", std::move(entities)}}
      .dump();
}

std::string poses_in_frame(std::int64_t stamp_ns, const std::string& world_frame,
                           const std::vector<msg::Transform>& poses) {
  json list = json::array();
  for (const auto& T : poses) list.push_back(pose_json(T));
  return json{{"timestamp", time_json(stamp_ns)}, {"frame_id", world_frame}, {"poses", std::move(list)}}.dump();
}

void Trajectory::add(const msg::RigPose& pose) {
  if (!has_usable_pose(pose)) return;
  last_stamp_ns_ = pose.trace().exposure_ns();
  poses_.push_back(pose.T_world_rig());
  if (poses_.size() > max_poses_) {
    // Keep every second pose, and always the newest.
    std::vector<msg::Transform> kept;
    kept.reserve(poses_.size() / 2 + 1);
    for (std::size_t i = 0; i + 1 < poses_.size(); i += 2) kept.push_back(poses_[i]);
    kept.push_back(poses_.back());
    poses_ = std::move(kept);
  }
}

std::string Trajectory::poses_in_frame(const std::string& world_frame) const {
  return live::poses_in_frame(last_stamp_ns_, world_frame, poses_);
}

std::string MapCloud::point_cloud(const std::string& world_frame) const {
  constexpr std::size_t kStride = 16;
  std::vector<std::uint8_t> data(map_.size() * kStride);
  std::size_t k = 0;
  for (const auto& [id, p] : map_.points()) {
    const float v[4] = {p.x, p.y, p.z, p.from_lidar ? 1.0f : 0.0f};
    std::memcpy(data.data() + k * kStride, v, sizeof v);  // little-endian host (x86-64, arm64)
    ++k;
  }
  constexpr int kFloat32 = 7;  // foxglove.NumericType FLOAT32
  json fields = json::array();
  const char* names[4] = {"x", "y", "z", "from_lidar"};
  for (int i = 0; i < 4; ++i) fields.push_back({{"name", names[i]}, {"offset", 4 * i}, {"type", kFloat32}});
  msg::Transform identity;
  identity.rotation().w(1.0);
  return json{{"timestamp", time_json(map_.stamp_ns())},
              {"frame_id", world_frame},
              {"pose", pose_json(identity)},
              {"point_stride", kStride},
              {"fields", std::move(fields)},
              {"data", base64(data)}}
      .dump();
}

std::string image_annotations(const msg::SelectedFeatures& selected, std::uint32_t camera_index, double scale) {
  json points = json::array();
  json colours = json::array();
  for (const auto& o : selected.observations()) {
    if (o.camera_index() != camera_index) continue;
    points.push_back({{"x", (o.u() + 0.5) * scale}, {"y", (o.v() + 0.5) * scale}});
    colours.push_back(o.depth_status() == msg::DEPTH_OK ? color(DepthColours::kLidar) : color(DepthColours::kNoDepth));
  }
  constexpr int kPoints = 1;  // foxglove.PointsAnnotationType POINTS
  const double transparent[4] = {0, 0, 0, 0};
  json annotation = {{"timestamp", time_json(selected.trace().exposure_ns())},
                     {"type", kPoints},
                     {"points", std::move(points)},
                     {"outline_color", color(DepthColours::kNoDepth)},
                     {"outline_colors", std::move(colours)},
                     {"fill_color", color(transparent)},
                     {"thickness", 3.0}};
  return json{{"circles", json::array()}, {"points", json::array({std::move(annotation)})}, {"texts", json::array()}}
      .dump();
}

std::string compressed_image(std::int64_t stamp_ns, const std::string& frame_id, const std::string& format,
                             std::span<const std::uint8_t> data) {
  return json{{"timestamp", time_json(stamp_ns)}, {"frame_id", frame_id}, {"data", base64(data)}, {"format", format}}
      .dump();
}

std::string health_json(const msg::Health& h) {
  json counters = json::object();
  for (const auto& c : h.counters()) counters[c.name().to_string()] = c.value();
  return json{{"stamp_ns", h.stamp_ns()},
              {"service", h.service().to_string()},
              {"host", h.host().to_string()},
              {"pid", h.pid()},
              {"state", msg::name(h.state())},
              {"counters", std::move(counters)},
              {"last_error", h.last_error().to_string()},
              {"last_error_ns", h.last_error_ns()}}
      .dump();
}

}  // namespace omnislam::live
