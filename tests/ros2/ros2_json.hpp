// Our ROS 2 message classes as JSON in the shape Foxglove's ROS 2 serializer
// uses (field names of the .msg files, times as {sec, nanosec}, byte arrays as
// arrays of numbers), to compare decoded messages with the reference's values.
#pragma once

#include <nlohmann/json.hpp>

#include "common/msg/ros2.hpp"

namespace omnislam::testing::ros2json {

using nlohmann::json;
namespace r = omnislam::ros2;

template <class C>
json arr(const C& c) {
  json a = json::array();
  for (const auto& v : c) a.push_back(v);
  return a;
}
inline json j(const r::Time& t) { return {{"sec", t.sec()}, {"nanosec", t.nanosec()}}; }
inline json j(const r::Header& h) { return {{"stamp", j(h.stamp())}, {"frame_id", h.frame_id()}}; }
inline json j(const r::Vector3& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
inline json j(const r::Point& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }
inline json j(const r::Quaternion& q) { return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}; }
inline json j(const r::Pose& p) { return {{"position", j(p.position())}, {"orientation", j(p.orientation())}}; }
inline json j(const r::PoseWithCovariance& p) { return {{"pose", j(p.pose())}, {"covariance", arr(p.covariance())}}; }
inline json j(const r::Twist& t) { return {{"linear", j(t.linear())}, {"angular", j(t.angular())}}; }
inline json j(const r::TwistWithCovariance& t) { return {{"twist", j(t.twist())}, {"covariance", arr(t.covariance())}}; }
inline json j(const r::Transform& t) { return {{"translation", j(t.translation())}, {"rotation", j(t.rotation())}}; }
inline json j(const r::TransformStamped& t) {
  return {{"header", j(t.header())}, {"child_frame_id", t.child_frame_id()}, {"transform", j(t.transform())}};
}
inline json j(const r::Image& m) {
  return {{"header", j(m.header())}, {"height", m.height()}, {"width", m.width()},
          {"encoding", m.encoding()}, {"is_bigendian", m.is_bigendian()}, {"step", m.step()},
          {"data", arr(m.data())}};
}
inline json j(const r::CompressedImage& m) {
  return {{"header", j(m.header())}, {"format", m.format()}, {"data", arr(m.data())}};
}
inline json j(const r::RegionOfInterest& m) {
  return {{"x_offset", m.x_offset()}, {"y_offset", m.y_offset()}, {"height", m.height()},
          {"width", m.width()}, {"do_rectify", m.do_rectify()}};
}
inline json j(const r::CameraInfo& m) {
  return {{"header", j(m.header())}, {"height", m.height()}, {"width", m.width()},
          {"distortion_model", m.distortion_model()}, {"d", arr(m.d())}, {"k", arr(m.k())},
          {"r", arr(m.r())}, {"p", arr(m.p())}, {"binning_x", m.binning_x()},
          {"binning_y", m.binning_y()}, {"roi", j(m.roi())}};
}
inline json j(const r::PointField& f) {
  return {{"name", f.name()}, {"offset", f.offset()}, {"datatype", f.datatype()}, {"count", f.count()}};
}
inline json j(const r::PointCloud2& m) {
  json fields = json::array();
  for (const auto& f : m.fields()) fields.push_back(j(f));
  return {{"header", j(m.header())}, {"height", m.height()}, {"width", m.width()},
          {"fields", fields}, {"is_bigendian", m.is_bigendian()}, {"point_step", m.point_step()},
          {"row_step", m.row_step()}, {"data", arr(m.data())}, {"is_dense", m.is_dense()}};
}
inline json j(const r::PoseStamped& m) { return {{"header", j(m.header())}, {"pose", j(m.pose())}}; }
inline json j(const r::PoseWithCovarianceStamped& m) { return {{"header", j(m.header())}, {"pose", j(m.pose())}}; }
inline json j(const r::Odometry& m) {
  return {{"header", j(m.header())}, {"child_frame_id", m.child_frame_id()}, {"pose", j(m.pose())},
          {"twist", j(m.twist())}};
}
inline json j(const r::TFMessage& m) {
  json t = json::array();
  for (const auto& x : m.transforms()) t.push_back(j(x));
  return {{"transforms", t}};
}

}  // namespace omnislam::testing::ros2json
