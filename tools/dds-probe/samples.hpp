// Deterministic, fully populated samples of every contract type, for round
// trips: sample k of type T is the same in every process, so a subscriber in
// another process (or vendor) can rebuild what it should have received and
// compare with operator==. Every field is set to a value that depends on k,
// so a field lost or shifted on the wire changes the comparison.
#pragma once

#include <cstdint>
#include <string>

#include "common/msg/messages.hpp"

namespace omnislam::fixtures {

inline std::uint8_t byte_at(std::uint64_t k, std::uint64_t i) {
  std::uint64_t x = (k + 1) * 0x9E3779B97F4A7C15ull ^ (i * 0xBF58476D1CE4E5B9ull);
  x ^= x >> 31;
  return static_cast<std::uint8_t>(x);
}

inline msg::Trace make_trace(std::uint64_t k) {
  msg::Trace t;
  t.exposure_ns(1'700'000'000'000'000'000ll + static_cast<long long>(k) * 50'000'000ll);
  t.frame_seq(k);
  for (int s = 0; s < 3; ++s) {
    msg::TraceStage st;
    st.stage(std::string("stage") + std::to_string(s));
    st.stamp_ns(t.exposure_ns() + (s + 1) * 1'000'000ll + static_cast<long long>(k));
    t.stages().push_back(st);
  }
  return t;
}

inline msg::Transform make_transform(std::uint64_t k) {
  msg::Transform tf;
  tf.translation().x(0.5 * static_cast<double>(k));
  tf.translation().y(-1.25 - static_cast<double>(k));
  tf.translation().z(3.0 + 1e-3 * static_cast<double>(k));
  tf.rotation().x(0.0);
  tf.rotation().y(0.6);
  tf.rotation().z(0.0);
  tf.rotation().w(0.8);
  return tf;
}

inline std::vector<std::uint8_t> make_descriptor(std::uint64_t k, std::uint64_t i) {
  std::vector<std::uint8_t> d(32);
  for (std::size_t b = 0; b < d.size(); ++b) d[b] = byte_at(k * 7919 + i, b);
  return d;
}

/// `scale` sets the size of the variable parts (pixels, points, features).
template <class T>
T make_sample(std::uint64_t k, std::size_t scale = 16);

template <>
inline msg::Image make_sample<msg::Image>(std::uint64_t k, std::size_t bytes) {
  msg::Image m;
  m.trace(make_trace(k));
  m.camera_index(static_cast<std::uint32_t>(k % 6));
  m.camera_name("cam" + std::to_string(k % 6));
  m.image_seq(1000 + k);
  m.encoding("rgb8");
  // Choose a width/height with width*height*3 close to `bytes`.
  const std::uint32_t width = bytes >= 1616 * 1232 * 3 ? 1616 : 64;
  const std::uint32_t height = static_cast<std::uint32_t>(std::max<std::size_t>(1, bytes / (width * 3)));
  m.width(width);
  m.height(height);
  m.step(width * 3);
  m.data().resize(static_cast<std::size_t>(m.step()) * height);
  for (std::size_t i = 0; i < m.data().size(); ++i) m.data()[i] = byte_at(k, i);
  return m;
}

inline msg::CameraCalibration make_camera(std::uint64_t k, int i) {
  msg::CameraCalibration c;
  c.name("cam" + std::to_string(i));
  c.model(i % 2 ? "equisolid" : "double-sphere");
  for (int p = 0; p < 6 + i; ++p) c.params().push_back(100.0 * i + p + 1e-3 * static_cast<double>(k));
  c.width(1616);
  c.height(1232);
  c.T_rig_cam(make_transform(k + i));
  c.max_fov_rad(1.6 + 0.01 * i);
  c.valid_circle_u(808.0 + i);
  c.valid_circle_v(616.0 - i);
  c.valid_circle_radius(i % 2 ? 600.0 : 0.0);
  return c;
}

template <>
inline msg::RigCalibration make_sample<msg::RigCalibration>(std::uint64_t k, std::size_t n) {
  msg::RigCalibration m;
  m.stamp_ns(123456789ll + static_cast<long long>(k));
  m.rig_name("rig" + std::to_string(k));
  for (int i = 0; i < static_cast<int>(std::min<std::size_t>(n, 6)); ++i)
    m.cameras().push_back(make_camera(k, i));
  m.has_lidar(true);
  m.lidar().name("lidar0");
  m.lidar().T_rig_lidar(make_transform(k + 100));
  m.lidar().num_rings(32);
  m.lidar().scan_rate_hz(10.0);
  return m;
}

template <>
inline msg::PointCloud make_sample<msg::PointCloud>(std::uint64_t k, std::size_t n) {
  msg::PointCloud m;
  m.trace(make_trace(k));
  m.sensor_name("lidar0");
  m.scan_seq(k);
  m.num_points(static_cast<std::uint32_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    m.xyz().push_back(0.01f * static_cast<float>(i));
    m.xyz().push_back(-0.02f * static_cast<float>(i + k));
    m.xyz().push_back(1.5f);
    m.intensity().push_back(static_cast<float>(byte_at(k, i)));
    m.ring().push_back(static_cast<std::uint16_t>(i % 32));
    m.time_offset_ns().push_back(static_cast<std::int32_t>(i * 1000));
  }
  return m;
}

inline msg::Feature make_feature(std::uint64_t k, std::size_t i) {
  msg::Feature f;
  f.id((static_cast<std::uint64_t>(k % 6) << 56) | (k * 100000 + i));
  f.u(10.5f + static_cast<float>(i));
  f.v(20.25f + static_cast<float>(k));
  f.bearing_cam({0.6f, 0.0f, 0.8f});
  f.age(static_cast<std::uint32_t>(i % 50));
  f.score(1.0f + static_cast<float>(i));
  f.descriptor(make_descriptor(k, i));
  return f;
}

template <>
inline msg::FeatureSet make_sample<msg::FeatureSet>(std::uint64_t k, std::size_t n) {
  msg::FeatureSet m;
  m.trace(make_trace(k));
  m.camera_index(static_cast<std::uint32_t>(k % 6));
  m.image_width(1616);
  m.image_height(1232);
  m.quota(static_cast<std::uint32_t>(n));
  m.num_candidates(static_cast<std::uint32_t>(2 * n));
  for (std::size_t i = 0; i < n; ++i) m.features().push_back(make_feature(k, i));
  return m;
}

template <>
inline msg::DepthSet make_sample<msg::DepthSet>(std::uint64_t k, std::size_t n) {
  msg::DepthSet m;
  m.trace(make_trace(k));
  m.camera_index(static_cast<std::uint32_t>(k % 6));
  m.scan_stamp_ns(999ll + static_cast<long long>(k));
  for (std::size_t i = 0; i < n; ++i) {
    msg::FeatureDepth d;
    d.feature_id(k * 1000 + i);
    d.range_m(1.0f + 0.1f * static_cast<float>(i));
    d.sigma_m(0.01f * static_cast<float>(i + 1));
    d.status(static_cast<msg::DepthStatus>(i % 9));
    d.support(static_cast<std::uint16_t>(i));
    m.depths().push_back(d);
  }
  return m;
}

template <>
inline msg::BudgetQuota make_sample<msg::BudgetQuota>(std::uint64_t k, std::size_t n) {
  msg::BudgetQuota m;
  m.trace(make_trace(k));
  m.total_budget(600);
  for (std::size_t i = 0; i < std::min<std::size_t>(n, 32); ++i) {
    msg::CameraQuota q;
    q.camera_index(static_cast<std::uint32_t>(i));
    q.quota(static_cast<std::uint32_t>(100 + i + k));
    q.weight(0.1f * static_cast<float>(i));
    q.selected(static_cast<std::uint32_t>(90 + i));
    m.quotas().push_back(q);
  }
  return m;
}

template <>
inline msg::SelectedFeatures make_sample<msg::SelectedFeatures>(std::uint64_t k, std::size_t n) {
  msg::SelectedFeatures m;
  m.trace(make_trace(k));
  m.num_cameras_in_frame(5);
  for (std::size_t i = 0; i < n; ++i) {
    msg::Observation o;
    o.camera_index(static_cast<std::uint32_t>(i % 5));
    o.feature_id(k * 7 + i);
    o.u(1.0f * static_cast<float>(i));
    o.v(2.0f * static_cast<float>(i));
    o.bearing_cam({0.0f, 0.6f, 0.8f});
    o.age(static_cast<std::uint32_t>(i));
    o.score(3.5f);
    o.range_m(12.5f);
    o.range_sigma_m(0.05f);
    o.depth_status(i % 2 ? msg::DEPTH_OK : msg::DEPTH_NO_RETURN);
    o.descriptor(make_descriptor(k, i));
    m.observations().push_back(o);
  }
  return m;
}

template <>
inline msg::TrackingFeedback make_sample<msg::TrackingFeedback>(std::uint64_t k, std::size_t n) {
  msg::TrackingFeedback m;
  m.trace(make_trace(k));
  for (std::size_t i = 0; i < n; ++i) {
    (i % 4 ? m.inlier_ids() : m.outlier_ids()).push_back(k * 31 + i);
  }
  for (std::uint32_t c = 0; c < 5; ++c) {
    msg::CameraResidual r;
    r.camera_index(c);
    r.inliers(100 + c);
    r.outliers(c);
    r.rms_residual_rad(1e-3f * static_cast<float>(c + 1));
    m.cameras().push_back(r);
  }
  return m;
}

template <>
inline msg::RigPose make_sample<msg::RigPose>(std::uint64_t k, std::size_t) {
  msg::RigPose m;
  m.trace(make_trace(k));
  m.T_world_rig(make_transform(k));
  for (int i = 0; i < 36; ++i) m.covariance()[i] = (i % 7 == 0) ? 1e-4 * (k + 1) : 1e-6 * i;
  m.state(msg::TRACKING_METRIC);
  m.num_observations(600);
  m.num_inliers(550 - static_cast<std::uint32_t>(k % 50));
  m.is_keyframe(k % 5 == 0);
  m.map_version(k / 5);
  return m;
}

template <>
inline msg::Keyframe make_sample<msg::Keyframe>(std::uint64_t k, std::size_t n) {
  msg::Keyframe m;
  m.trace(make_trace(k));
  m.keyframe_id(k);
  m.T_world_rig(make_transform(k));
  for (std::size_t i = 0; i < n; ++i) {
    msg::KeyframeObservation o;
    o.camera_index(static_cast<std::uint32_t>(i % 5));
    o.feature_id(i);
    o.map_point_id(i % 3 ? i + 1 : 0);
    o.bearing_cam({0.8f, 0.0f, 0.6f});
    m.observations().push_back(o);
  }
  return m;
}

template <>
inline msg::MapPoints make_sample<msg::MapPoints>(std::uint64_t k, std::size_t n) {
  msg::MapPoints m;
  m.stamp_ns(42ll + static_cast<long long>(k));
  m.map_version(k);
  m.full_snapshot(k % 2 == 0);
  for (std::size_t i = 0; i < n; ++i) {
    msg::MapPoint p;
    p.id(i + 1);
    p.p_world().x(static_cast<double>(i));
    p.p_world().y(static_cast<double>(k));
    p.p_world().z(-1.0);
    p.sigma_m(0.02f);
    p.num_observations(static_cast<std::uint32_t>(3 + i % 4));
    p.from_lidar(i % 2 == 0);
    p.descriptor(make_descriptor(k, i));
    m.points().push_back(p);
  }
  m.removed_ids({k + 1000, k + 1001});
  return m;
}

template <>
inline msg::Health make_sample<msg::Health>(std::uint64_t k, std::size_t n) {
  msg::Health m;
  m.stamp_ns(7ll + static_cast<long long>(k));
  m.service("tracker" + std::to_string(k % 6));
  m.host("vehicle-pc-1");
  m.pid(4242);
  m.state(msg::SERVICE_DEGRADED);
  for (std::size_t i = 0; i < std::min<std::size_t>(n, 64); ++i) {
    msg::Counter c;
    c.name("counter_" + std::to_string(i));
    c.value(k * 1000 + i);
    m.counters().push_back(c);
  }
  m.last_error("cam0/image: frame 12 is 640x480, calibration says 1616x1232");
  m.last_error_ns(5ll + static_cast<long long>(k));
  return m;
}

template <>
inline msg::FrameAck make_sample<msg::FrameAck>(std::uint64_t k, std::size_t) {
  msg::FrameAck m;
  m.service("record" + std::to_string(k % 3));
  m.exposure_ns(make_trace(k).exposure_ns());
  m.frame_seq(k);
  m.stamp_ns(9ll + static_cast<long long>(k));
  return m;
}

}  // namespace omnislam::fixtures
