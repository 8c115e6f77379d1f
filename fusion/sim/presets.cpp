#include "fusion/sim/presets.hpp"

#include <cmath>

#include <fmt/format.h>

#include "common/camera/rig_io.hpp"

namespace omnislam::sim {
namespace {

Eigen::Isometry3d pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

// A horizontal camera looking at yaw psi (rad, from rig +x towards +y).
Eigen::Matrix3d horizontal(double psi) {
  return camera_rotation(Eigen::Vector3d(std::cos(psi), std::sin(psi), 0.0),
                         Eigen::Vector3d(std::sin(psi), -std::cos(psi), 0.0));
}

struct Scaled {
  int width, height;
  double sx, sy;
  double u(double cx) const { return (cx + 0.5) * sx - 0.5; }
  double v(double cy) const { return (cy + 0.5) * sy - 0.5; }
};

Scaled scaled(int w, int h, double s) {
  Scaled r;
  r.width = std::max(8, static_cast<int>(std::lround(w * s)));
  r.height = std::max(8, static_cast<int>(std::lround(h * s)));
  r.sx = static_cast<double>(r.width) / w;
  r.sy = static_cast<double>(r.height) / h;
  return r;
}

Result<Camera> make_camera(const std::string& model, const std::vector<double>& params, int w,
                           int h, ValidArea area = {}) {
  auto m = make_camera_model(model, params);
  if (!m) return m.error();
  Camera cam(*m, w, h, area);
  if (auto s = cam.validate(); !s) return s.error();
  return cam;
}

Result<SimRig> ladybug5(double s) {
  SimRig r;
  r.name = "ladybug5";
  const Scaled z = scaled(1616, 1232, s);
  const double f = 750.0;
  for (int i = 0; i < 6; ++i) {
    auto cam = make_camera("kannala-brandt",
                           {f * z.sx, f * z.sy, z.u(807.5), z.v(615.5), -0.02, 0.005, 0.0, 0.0},
                           z.width, z.height);
    if (!cam) return cam.error();
    RigCamera rc;
    rc.name = fmt::format("cam{}", i);
    rc.camera = *cam;
    if (i < 5) {
      const double psi = 2.0 * M_PI * i / 5.0;
      rc.T_rig_cam = pose(horizontal(psi), 0.065 * Eigen::Vector3d(std::cos(psi), std::sin(psi), 0));
    } else {
      rc.T_rig_cam = pose(camera_rotation(Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitY()),
                          Eigen::Vector3d(0, 0, 0.07));
    }
    r.rig.cameras.push_back(rc);
  }
  r.rig.lidar = RigLidar{"lidar0", pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.25, 0, -0.2))};
  return r;
}

Result<SimRig> theta_dual(double s) {
  SimRig r;
  r.name = "theta_dual";
  const Scaled z = scaled(960, 960, s);
  const double f = 310.0 * z.sx;
  ValidArea area;
  area.max_angle_rad = 95.0 * M_PI / 180.0;
  area.circle_cx = z.u(479.5);
  area.circle_cy = z.v(479.5);
  area.circle_radius = 479.0 * z.sx;
  const double psi[2] = {0.0, M_PI};
  for (int i = 0; i < 2; ++i) {
    auto cam = make_camera("equisolid",
                           {f, z.u(479.5), z.v(479.5), 0.02, -0.004, 0.0005, 3e-4, -2e-4,
                            0.4 * z.sx, -0.1 * z.sx},
                           z.width, z.height, area);
    if (!cam) return cam.error();
    RigCamera rc;
    rc.name = i == 0 ? "front" : "back";
    rc.camera = *cam;
    rc.T_rig_cam = pose(horizontal(psi[i]), Eigen::Vector3d(i == 0 ? 0.012 : -0.012, 0, 0));
    r.rig.cameras.push_back(rc);
  }
  r.rig.lidar = RigLidar{"lidar0", pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.3))};
  return r;
}

Result<SimRig> stereo_pinhole(double s) {
  SimRig r;
  r.name = "stereo_pinhole";
  const Scaled z = scaled(752, 480, s);
  for (int i = 0; i < 2; ++i) {
    auto cam = make_camera("pinhole-radtan",
                           {460.0 * z.sx, 460.0 * z.sy, z.u(375.5), z.v(239.5), -0.05, 0.01, 1e-4,
                            -1e-4, 0.0},
                           z.width, z.height);
    if (!cam) return cam.error();
    RigCamera rc;
    rc.name = i == 0 ? "left" : "right";
    rc.camera = *cam;
    rc.T_rig_cam = pose(horizontal(0.0), Eigen::Vector3d(0.0, i == 0 ? 0.06 : -0.06, 0));
    r.rig.cameras.push_back(rc);
  }
  r.rig.lidar = RigLidar{"lidar0", pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0.15))};
  return r;
}

Result<SimRig> nuscenes6(double s) {
  SimRig r;
  r.name = "nuscenes6";
  const Scaled z = scaled(1600, 900, s);
  struct Spec {
    const char* name;
    double yaw_deg, f;
    Eigen::Vector3d t;
  };
  const Spec specs[] = {{"CAM_FRONT", 0.0, 1266.0, {1.70, 0.00, 0.0}},
                        {"CAM_FRONT_RIGHT", -55.0, 1260.0, {1.55, -0.49, 0.0}},
                        {"CAM_BACK_RIGHT", -110.0, 1260.0, {1.04, -0.47, 0.0}},
                        {"CAM_BACK", 180.0, 800.0, {0.03, 0.00, 0.0}},
                        {"CAM_BACK_LEFT", 110.0, 1260.0, {1.03, 0.48, 0.0}},
                        {"CAM_FRONT_LEFT", 55.0, 1260.0, {1.52, 0.49, 0.0}}};
  for (const auto& sp : specs) {
    auto cam = make_camera("pinhole-radtan",
                           {sp.f * z.sx, sp.f * z.sy, z.u(799.5), z.v(449.5), 0, 0, 0, 0, 0},
                           z.width, z.height);
    if (!cam) return cam.error();
    RigCamera rc;
    rc.name = sp.name;
    rc.camera = *cam;
    rc.T_rig_cam = pose(horizontal(sp.yaw_deg * M_PI / 180.0), sp.t);
    r.rig.cameras.push_back(rc);
  }
  r.rig.lidar = RigLidar{"lidar0", pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.94, 0, 0.3))};
  return r;
}

}  // namespace

Eigen::Matrix3d camera_rotation(const Eigen::Vector3d& z_rig, const Eigen::Vector3d& x_rig) {
  const Eigen::Vector3d z = z_rig.normalized();
  const Eigen::Vector3d x = (x_rig - x_rig.dot(z) * z).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

std::vector<std::string> preset_names() {
  return {"ladybug5", "theta_dual", "stereo_pinhole", "nuscenes6"};
}

Result<SimRig> make_preset(const std::string& name, double scale) {
  if (!(scale > 0.0 && scale <= 4.0)) {
    return fail(fmt::format("preset scale: must be in (0, 4], got {}", scale));
  }
  Result<SimRig> r = fail("");
  if (name == "ladybug5") {
    r = ladybug5(scale);
  } else if (name == "theta_dual") {
    r = theta_dual(scale);
  } else if (name == "stereo_pinhole") {
    r = stereo_pinhole(scale);
  } else if (name == "nuscenes6") {
    r = nuscenes6(scale);
  } else {
    return fail(fmt::format("preset: unknown name '{}' (expected ladybug5, theta_dual, "
                            "stereo_pinhole, nuscenes6)",
                            name));
  }
  if (!r) r.error().context(fmt::format("preset {}", name));
  return r;
}

Result<SimRig> load_rig(const std::string& rig_yaml_path) {
  auto rig = read_rig_yaml(rig_yaml_path);
  if (!rig) return rig.error();
  SimRig r;
  r.name = rig_yaml_path;
  r.rig = std::move(*rig);
  for (std::size_t i = 0; i < r.rig.cameras.size(); ++i) {
    if (auto s = r.rig.cameras[i].camera.validate(); !s) {
      return fail(fmt::format("{}: cameras[{}]: {}", rig_yaml_path, i, s.message()));
    }
  }
  return r;
}

}  // namespace omnislam::sim
