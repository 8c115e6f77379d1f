// The pipeline's messages -> the live view's converted channels (live/*,
// JSON with Foxglove's schemas: foxglove_convert.hpp), with the state that
// needs: the cameras of the calibration, the trajectory so far, the map as
// its snapshots and deltas leave it. One converter for the two users:
//   - the live bridge (bridge.cpp), fed by DDS, which sends each message on
//     the WebSocket channel of its topic;
//   - omnislam-convert --foxglove (tools/convert), fed by a recording, which
//     writes them into an MCAP beside the recorded topics.
// No DDS, no sockets, no clock: the caller says when (log time) and how
// often (thumbnails, aggregates). Not thread-safe: one caller at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/eval/start_alignment.hpp"
#include "common/msg/messages.hpp"
#include "services/live_bridge/foxglove_convert.hpp"

namespace omnislam::live {

/// A converted channel: its topic and schema name (foxglove_convert.hpp).
struct LiveChannel {
  std::string topic;
  const char* schema = nullptr;
};
/// One message of a converted channel.
struct LiveMessage {
  std::string topic;
  std::string payload;  ///< JSON
};

/// The converted channels that do not depend on the camera count:
/// live/pose, live/trajectory, live/tf, live/tf/cameras, live/scene, live/map,
/// live/health, and with a ground truth live/ground_truth.
std::vector<LiveChannel> fixed_live_channels(bool with_ground_truth);
/// Camera i's: live/cam/<i>/image (thumbnails) and live/cam/<i>/features.
std::vector<LiveChannel> camera_live_channels(std::size_t i);
/// The schema name of a converted channel's topic (of the two lists above); nullptr for another topic.
const char* live_schema(const std::string& topic);

/// The pipeline topics the converter turns into live/* channels (convert()),
/// besides the camera images (thumbnail()).
bool converted_topic(const std::string& topic);
/// i of omnislam/cam/<i>/image, else nullopt.
std::optional<std::size_t> image_camera(const std::string& topic);

struct LiveConverterOptions {
  std::uint32_t thumbnail_width = 320;  ///< thumbnails at most this wide [px] (0 = full size)
  std::string world_frame = "world";    ///< frame id of poses, trajectory and map
  std::string rig_frame = "rig";        ///< frame id of the rig (child of live/tf)
};

class LiveConverter {
 public:
  explicit LiveConverter(LiveConverterOptions o = {}) : o_(std::move(o)) {}
  LiveConverter(const LiveConverter&) = delete;
  LiveConverter& operator=(const LiveConverter&) = delete;

  /// A reference trajectory (eval::read_trajectory): shown as
  /// live/ground_truth in the estimate's world, start-aligned
  /// (eval::StartAlignment) at the first metric or relocalised pose, sent
  /// then (and again when a new run aligns again); pose_error_m() from then on.
  void set_ground_truth(eval::Trajectory reference, std::size_t max_poses = 10000);
  bool has_ground_truth() const { return gt_ != nullptr; }
  /// The start-aligned position error of the newest tracked pose [m].
  std::optional<double> pose_error_m() const { return pose_error_m_; }

  /// live/pose and live/tf for a usable pose (has_usable_pose); the
  /// trajectory takes it (a frame counter going back starts a new path: a
  /// replay restarted); live/ground_truth when it aligns the reference.
  std::vector<LiveMessage> on_pose(const msg::RigPose& p);
  /// live/tf/cameras and live/scene (camera_scene); the cameras (and the
  /// scale of their overlays) follow the calibration: cameras() grows to its
  /// camera count.
  std::vector<LiveMessage> on_calibration(const msg::RigCalibration& c);
  /// live/cam/<i>/features for every camera known.
  std::vector<LiveMessage> on_selected(const msg::SelectedFeatures& s);
  /// live/health.
  std::vector<LiveMessage> on_health(const msg::Health& h);
  /// The map takes the snapshot or delta (sent by aggregates()).
  void on_map(const msg::MapPoints& m);

  /// Any of the above by type name (msg::type_name_v), decoded from CDR;
  /// other types give nothing. The error names `topic` and the problem.
  Result<std::vector<LiveMessage>> convert(const std::string& topic, const std::string& type,
                                           std::span<const std::uint8_t> cdr);

  /// live/cam/<i>/image for camera i's image (make_thumbnail), and the scale
  /// of its feature overlays from then on. Pure apart from that scale:
  /// thumbnail_of() (no state) + set_scale() let a caller encode outside its lock.
  Result<LiveMessage> thumbnail(std::size_t camera, const msg::Image& image);
  struct EncodedThumbnail {
    LiveMessage message;
    double scale = 1.0;
  };
  static Result<EncodedThumbnail> thumbnail_of(std::size_t camera, const std::string& camera_name,
                                               const msg::Image& image, std::uint32_t max_width);
  void set_scale(std::size_t camera, double scale);

  /// live/trajectory and live/map, each when it changed since the last call.
  std::vector<LiveMessage> aggregates();

  std::size_t cameras() const { return cameras_.size(); }
  const std::string& camera_name(std::size_t i) const { return cameras_.at(i).name; }
  std::size_t map_points() const { return map_.size(); }
  std::size_t trajectory_poses() const { return trajectory_.size(); }
  const LiveConverterOptions& options() const { return o_; }

 private:
  double scale_for(std::uint32_t width) const;
  struct Camera {
    std::string name;
    double scale = 1.0;
  };
  LiveConverterOptions o_;
  std::vector<Camera> cameras_;
  Trajectory trajectory_;
  MapCloud map_;
  bool trajectory_dirty_ = false, map_dirty_ = false;
  std::uint64_t poses_ = 0, last_frame_seq_ = 0;
  std::unique_ptr<eval::Trajectory> gt_;  // stable: alignment_ refers to it
  std::optional<eval::StartAlignment> alignment_;
  std::size_t gt_max_poses_ = 10000;
  std::optional<double> pose_error_m_;
};

}  // namespace omnislam::live
