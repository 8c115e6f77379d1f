#include "services/ros2_bridge/ros2_output.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include <Eigen/Geometry>

namespace omnislam::ros2bridge {

static_assert(std::endian::native == std::endian::little, "PointCloud2 data is written little endian");

Status OutputOptions::validate() const {
  if (map_frame.empty()) return fail("--map-frame: empty frame name");
  if (odom_frame.empty()) return fail("--odom-frame: empty frame name");
  if (base_frame.empty()) return fail("--base-frame: empty frame name");
  if (map_frame == odom_frame || odom_frame == base_frame || map_frame == base_frame)
    return fail("--map-frame, --odom-frame, --base-frame: the three frames must differ ('" + map_frame +
                "', '" + odom_frame + "', '" + base_frame + "')");
  if (!(unknown_variance > 0) || !std::isfinite(unknown_variance))
    return fail("--unknown-variance: must be a finite number > 0");
  return {};
}

namespace {
Eigen::Quaterniond rotation_of(const msg::RigPose& p) {
  const auto& q = p.T_world_rig().rotation();
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).normalized();
}
bool initialising(const msg::RigPose& p) { return p.state() == msg::TRACKING_INITIALISING; }
}  // namespace

std::array<double, 36> ros_pose_covariance(const msg::RigPose& pose) {
  Eigen::Matrix<double, 6, 6> S;
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) S(r, c) = pose.covariance()[6 * r + c];
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix3d R = rotation_of(pose).toRotationMatrix();
  J.topLeftCorner<3, 3>() = R;
  J.bottomRightCorner<3, 3>() = R;
  const Eigen::Matrix<double, 6, 6> C = J * S * J.transpose();
  std::array<double, 36> out{};
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) out[6 * r + c] = 0.5 * (C(r, c) + C(c, r));  // exactly symmetric
  return out;
}

std::optional<ros2::Odometry> Ros2Output::odometry(const msg::RigPose& pose) const {
  if (initialising(pose)) return std::nullopt;
  ros2::Odometry o;
  o.header(ros2::make_header(pose.trace().exposure_ns(), options_.odom_frame));
  o.child_frame_id(options_.base_frame);
  const auto& t = pose.T_world_rig().translation();
  const Eigen::Quaterniond q = rotation_of(pose);
  o.pose().pose().position().x(t.x());
  o.pose().pose().position().y(t.y());
  o.pose().pose().position().z(t.z());
  o.pose().pose().orientation().x(q.x());
  o.pose().pose().orientation().y(q.y());
  o.pose().pose().orientation().z(q.z());
  o.pose().pose().orientation().w(q.w());
  std::array<double, 36> cov = ros_pose_covariance(pose);
  const double u = options_.unknown_variance;
  auto unknown = [&](int first, int last) {  // rows/columns first..last-1 unknown
    for (int i = first; i < last; ++i)
      for (int j = 0; j < 6; ++j) cov[6 * i + j] = cov[6 * j + i] = 0.0;
    for (int i = first; i < last; ++i) cov[6 * i + i] = u;
  };
  if (pose.state() == msg::TRACKING_LOST) unknown(0, 6);
  if (pose.state() == msg::TRACKING_UP_TO_SCALE) unknown(0, 3);
  o.pose().covariance(cov);
  std::array<double, 36> twist{};
  for (int i = 0; i < 6; ++i) twist[6 * i + i] = u;
  o.twist().covariance(twist);
  return o;
}

std::optional<ros2::TFMessage> Ros2Output::tf(const msg::RigPose& pose) const {
  if (initialising(pose)) return std::nullopt;
  ros2::TFMessage m;
  ros2::TransformStamped map_odom;
  map_odom.header(ros2::make_header(pose.trace().exposure_ns(), options_.map_frame));
  map_odom.child_frame_id(options_.odom_frame);
  map_odom.transform().rotation(ros2::identity_quaternion());
  ros2::TransformStamped odom_base;
  odom_base.header(ros2::make_header(pose.trace().exposure_ns(), options_.odom_frame));
  odom_base.child_frame_id(options_.base_frame);
  const auto& t = pose.T_world_rig().translation();
  const Eigen::Quaterniond q = rotation_of(pose);
  odom_base.transform().translation().x(t.x());
  odom_base.transform().translation().y(t.y());
  odom_base.transform().translation().z(t.z());
  odom_base.transform().rotation().x(q.x());
  odom_base.transform().rotation().y(q.y());
  odom_base.transform().rotation().z(q.z());
  odom_base.transform().rotation().w(q.w());
  m.transforms().push_back(std::move(map_odom));
  m.transforms().push_back(std::move(odom_base));
  return m;
}

ros2::PointCloud2 Ros2Output::map_cloud(const msg::MapPoints& points) {
  map_.apply(points);
  constexpr std::uint32_t kStep = 16;  // x, y, z, sigma: float32 each
  ros2::PointCloud2 c;
  c.header(ros2::make_header(points.stamp_ns(), options_.map_frame));
  c.height(1);
  c.width(static_cast<std::uint32_t>(map_.size()));
  const char* names[] = {"x", "y", "z", "sigma"};
  for (std::uint32_t i = 0; i < 4; ++i) {
    ros2::PointField f;
    f.name(names[i]);
    f.offset(4 * i);
    f.datatype(static_cast<std::uint8_t>(ros2::PointFieldType::FLOAT32));
    f.count(1);
    c.fields().push_back(f);
  }
  c.is_bigendian(false);
  c.point_step(kStep);
  c.row_step(static_cast<std::uint32_t>(kStep * map_.size()));
  std::vector<std::uint8_t> data(kStep * map_.size());
  std::size_t at = 0;
  for (const auto& [id, p] : map_.points()) {
    const float v[4] = {p.x, p.y, p.z, p.sigma_m};
    std::memcpy(data.data() + at, v, sizeof v);  // little-endian host (is_bigendian false)
    at += kStep;
  }
  c.data(std::move(data));
  c.is_dense(true);
  return c;
}

}  // namespace omnislam::ros2bridge
