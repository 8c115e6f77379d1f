#include "common/msg/rig_calibration.hpp"

#include <cmath>

#include "common/msg/validate.hpp"

namespace omnislam::msg {

Transform to_msg(const Eigen::Isometry3d& T) {
  Transform t;
  const Eigen::Vector3d p = T.translation();
  Eigen::Quaterniond q(T.rotation());
  q.normalize();
  t.translation().x(p.x());
  t.translation().y(p.y());
  t.translation().z(p.z());
  t.rotation().x(q.x());
  t.rotation().y(q.y());
  t.rotation().z(q.z());
  t.rotation().w(q.w());
  return t;
}

Result<Eigen::Isometry3d> from_msg(const Transform& t, std::string_view what) {
  if (auto s = validate(t, what); !s) return s.error();
  Eigen::Quaterniond q(t.rotation().w(), t.rotation().x(), t.rotation().y(), t.rotation().z());
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(t.translation().x(), t.translation().y(), t.translation().z());
  return T;
}

RigCalibration to_msg(const Rig& rig, const std::string& rig_name, TimeNs stamp_ns) {
  RigCalibration m;
  m.stamp_ns(stamp_ns);
  m.rig_name(rig_name);
  for (const auto& rc : rig.cameras) {
    CameraCalibration c;
    c.name(rc.name);
    c.model(std::string(rc.camera.model().name()));
    c.params(rc.camera.model().params_vector());
    c.width(static_cast<std::uint32_t>(rc.camera.width()));
    c.height(static_cast<std::uint32_t>(rc.camera.height()));
    c.T_rig_cam(to_msg(rc.T_rig_cam));
    const ValidArea& a = rc.camera.valid_area();
    c.max_fov_rad(a.max_angle_rad >= M_PI ? 0.0 : a.max_angle_rad);
    c.valid_circle_u(a.circle_cx);
    c.valid_circle_v(a.circle_cy);
    c.valid_circle_radius(a.has_circle() ? a.circle_radius : 0.0);
    m.cameras().push_back(c);
  }
  m.has_lidar(rig.lidar.has_value());
  if (rig.lidar) {
    m.lidar().name(rig.lidar->name);
    m.lidar().T_rig_lidar(to_msg(rig.lidar->T_rig_lidar));
  }
  return m;
}

Result<Rig> from_msg(const RigCalibration& m, std::string_view what) {
  if (auto s = validate(m, what); !s) return s.error();
  Rig rig;
  for (std::size_t i = 0; i < m.cameras().size(); ++i) {
    const auto& c = m.cameras()[i];
    const std::string where = std::string(what) + ": cameras[" + std::to_string(i) + "] ('" +
                              c.name().to_string() + "')";
    auto model = make_camera_model(c.model().to_string(), c.params());
    if (!model) return model.error().context(where);
    ValidArea area;
    area.max_angle_rad = c.max_fov_rad() > 0 ? c.max_fov_rad() : M_PI;
    area.circle_cx = c.valid_circle_u();
    area.circle_cy = c.valid_circle_v();
    area.circle_radius = c.valid_circle_radius();
    Camera camera(std::move(*model), static_cast<int>(c.width()), static_cast<int>(c.height()), area);
    if (auto s = camera.validate(); !s) return s.error().context(where);
    auto T = from_msg(c.T_rig_cam(), where + ".T_rig_cam");
    if (!T) return T.error();
    rig.cameras.push_back({c.name().to_string(), std::move(camera), *T});
  }
  if (m.has_lidar()) {
    auto T = from_msg(m.lidar().T_rig_lidar(), std::string(what) + ": lidar.T_rig_lidar");
    if (!T) return T.error();
    rig.lidar = RigLidar{m.lidar().name().to_string(), *T};
  }
  return rig;
}

}  // namespace omnislam::msg
