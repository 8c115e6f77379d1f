// Recorded sensor data as one time-ordered stream of events, whatever the
// source: an EuRoC/ASL folder (what the simulator writes, and real EuRoC
// datasets), a KITTI raw drive folder, or an MCAP file (ours or a ROS 2 bag).
//
//   auto ds = dataset::open_dataset("/data/run1");          // detects the format
//   while (auto e = (*ds)->next()) {                         // Result<optional<Event>>
//     if (!*e) break;
//     std::visit(..., **e);                                  // Calibration | Image | Scan
//   }
//
// The calibration comes first; images and scans follow in stamp order
// (cameras by index, then the LiDAR, for equal stamps). Bad input — a
// missing image, a truncated scan, an image whose size disagrees with the
// calibration, stamps out of order or repeated — is a warning that names the
// file (and the line or byte offset); whatever can be used is still
// delivered. next() fails only when nothing more can be read.
// No OpenCV here: images are delivered as the file's bytes (encoding "png",
// "jpeg") or as raw pixels when the source holds raw pixels (MCAP).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "common/camera/rig.hpp"
#include "common/core/result.hpp"
#include "common/core/time.hpp"

namespace omnislam::dataset {

struct CalibrationEvent {
  Rig rig;
  std::string rig_name;
  std::string source;  ///< file it came from
  /// What the rig frame is, e.g. "imu (Kalibr T_cam_imu)", "cam0",
  /// "body (EuRoC T_BS)" (empty when the source does not say).
  std::string rig_frame;
  /// Where T_rig_lidar came from (a file and key); empty without a LiDAR.
  std::string lidar_source;
};

struct ImageEvent {
  int camera_index = 0;
  TimeNs stamp_ns = 0;       ///< exposure time [ns]
  std::string encoding;      ///< "png", "jpeg" (file bytes) or "mono8", "rgb8", "bgr8", "mono16"
  std::uint32_t width = 0;   ///< [px] (from the file header for png; 0 when unknown)
  std::uint32_t height = 0;  ///< [px]
  std::uint32_t step = 0;    ///< bytes per row for raw encodings, 0 for compressed
  std::vector<std::uint8_t> data;
  std::string source;        ///< file (or "file.mcap@offset") it came from
};

/// One LiDAR sweep, structure of arrays (as msg::PointCloud).
struct ScanEvent {
  TimeNs stamp_ns = 0;                    ///< start of the sweep [ns]
  std::string sensor_name = "lidar0";
  std::vector<float> xyz;                 ///< p_lidar [m], 3 per point
  std::vector<float> intensity;           ///< one per point, or empty
  std::vector<std::int32_t> time_offset_ns;  ///< point time - stamp_ns [ns], or empty
  std::vector<std::uint16_t> ring;        ///< or empty
  std::string source;
  std::size_t num_points() const { return xyz.size() / 3; }
};

using Event = std::variant<CalibrationEvent, ImageEvent, ScanEvent>;
/// Image/scan stamp; calibration: 0.
TimeNs event_stamp(const Event& e);

struct DatasetOptions {
  /// Called for every warning (default: logged with omnislam::log()).
  std::function<void(const std::string&)> on_warning;
  /// ROS 2 bags: the tf frame that is our rig frame. T_rig_cam and
  /// T_rig_lidar are looked up in the bag's /tf_static from this frame to the
  /// frame_id of each camera's images and of the point clouds (docs/ros2.md).
  std::string ros2_rig_frame = "base_link";
};

class DatasetReader {
 public:
  virtual ~DatasetReader() = default;
  /// The next event; std::nullopt at the end.
  virtual Result<std::optional<Event>> next() = 0;
  /// Back to the start (the calibration is delivered again).
  virtual Status rewind() = 0;
  /// "EuRoC folder /data/run1", ...
  virtual std::string description() const = 0;
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Records a warning and passes it to DatasetOptions::on_warning.
  void warn(const std::string& message);

 protected:
  explicit DatasetReader(DatasetOptions options) : options_(std::move(options)) {}
  DatasetOptions options_;
  std::vector<std::string> warnings_;
};

/// An EuRoC/ASL folder (<root>/mav0/cam<i>/data.csv ..., see docs/datasets.md).
Result<std::unique_ptr<DatasetReader>> open_euroc(const std::string& root, DatasetOptions options = {});
/// A KITTI raw drive folder (image_0<i>/, velodyne_points/, calib_*.txt in it or its parent).
Result<std::unique_ptr<DatasetReader>> open_kitti(const std::string& root, DatasetOptions options = {});
/// One ground-truth pose of a dataset: the rig in the dataset's world frame.
struct GroundTruthPose {
  TimeNs stamp_ns = 0;
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
};

struct GroundTruth {
  std::string source;       ///< "KITTI oxts <drive>/oxts (rig = rectified cam0)"
  std::string world_frame;  ///< what the world frame is
  std::vector<GroundTruthPose> poses;  ///< in file order
  std::vector<std::string> warnings;   ///< lines / files skipped, each named
};

/// A KITTI raw drive's GPS/IMU ground truth: oxts/timestamps.txt and
/// oxts/data/<10 digits>.txt (lat, lon, alt, roll, pitch, yaw, ...), as the
/// KITTI devkit converts it (Mercator projection with the scale of the first
/// latitude, R = Rz(yaw) Ry(pitch) Rx(roll), world = the first oxts pose's
/// IMU frame: x forward, y left, z up), carried to the rig (rectified cam0)
/// by calib_imu_to_velo.txt, calib_velo_to_cam.txt and R_rect_00 of
/// calib_cam_to_cam.txt (in the drive folder or its parent). A missing
/// calibration file or no readable oxts line is an error naming the file; a
/// bad line or missing data file is a warning and that pose is skipped.
Result<GroundTruth> read_kitti_oxts(const std::string& drive);

/// An MCAP file with omnislam topics (omgidl/cdr) or ROS 2 topics
/// (ros2msg/cdr: sensor_msgs/msg/Image, CompressedImage, PointCloud2, CameraInfo).
Result<std::unique_ptr<DatasetReader>> open_mcap(const std::string& path, DatasetOptions options = {});
/// Chooses by content: a file → MCAP; a folder with mav0/ → EuRoC; a folder
/// with image_00/ or velodyne_points/ → KITTI.
Result<std::unique_ptr<DatasetReader>> open_dataset(const std::string& path, DatasetOptions options = {});

/// Width and height from a PNG file's IHDR (nullopt when not a PNG).
std::optional<std::pair<std::uint32_t, std::uint32_t>> png_size(std::span<const std::uint8_t> bytes);
/// Width and height from a JPEG file's frame header (SOFn; nullopt when none).
std::optional<std::pair<std::uint32_t, std::uint32_t>> jpeg_size(std::span<const std::uint8_t> bytes);
/// Names compressed image bytes in `e` (the one test the file readers and
/// ROS 2 CompressedImage use): a PNG sets encoding "png" and the size from its
/// IHDR, a JPEG (SOI marker FF D8) encoding "jpeg" (size left as it is: known
/// at decode). False for anything else (`e` unchanged).
bool identify_compressed(std::span<const std::uint8_t> bytes, ImageEvent* e);

/// The guard every decode of PNG / JPEG bytes runs first (the replayer, the
/// in-process pipeline, the tracker): the size the header claims must be
/// within limits::kMaxImageSide per side, so a damaged or hostile header is
/// an error ("PNG header claims 60000x60000 px, more than ...") and not an
/// OpenCV exception or a multi-GB allocation. `encoding` is "png" or "jpeg";
/// the caller names the source.
Status check_image_header(std::span<const std::uint8_t> bytes, const std::string& encoding);

}  // namespace omnislam::dataset
