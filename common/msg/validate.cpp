#include "common/msg/validate.hpp"

#include <cmath>
#include <set>
#include <string>

namespace omnislam::msg {
namespace {

std::string at(std::string_view what, const std::string& field) {
  return std::string(what) + ": " + field;
}
bool finite(double v) { return std::isfinite(v); }

}  // namespace

int bytes_per_pixel(std::string_view e) {
  if (e == "mono8") return 1;
  if (e == "mono16") return 2;
  if (e == "rgb8" || e == "bgr8") return 3;
  if (e == "rgba8" || e == "bgra8") return 4;
  if (e == "jpeg" || e == "png") return 0;
  return -1;
}

Status validate(const Transform& t, std::string_view what) {
  const auto& p = t.translation();
  const auto& q = t.rotation();
  if (!finite(p.x()) || !finite(p.y()) || !finite(p.z()))
    return fail(at(what, "translation is not finite"));
  const double n = std::sqrt(q.x() * q.x() + q.y() * q.y() + q.z() * q.z() + q.w() * q.w());
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-6)
    return fail(at(what, "rotation quaternion has norm " + std::to_string(n) + ", not 1"));
  return {};
}

Status validate(const Image& m, std::string_view what) {
  const std::string enc = m.encoding().to_string();
  const int bpp = bytes_per_pixel(enc);
  if (bpp < 0) return fail(at(what, "unknown encoding '" + enc + "'"));
  if (m.width() == 0 || m.height() == 0)
    return fail(at(what, "empty image (" + std::to_string(m.width()) + "x" +
                             std::to_string(m.height()) + ")"));
  if (bpp == 0) {
    if (m.data().empty()) return fail(at(what, "compressed image without data"));
    return {};
  }
  const std::uint64_t row = static_cast<std::uint64_t>(m.width()) * static_cast<std::uint64_t>(bpp);
  if (m.step() < row)
    return fail(at(what, "step " + std::to_string(m.step()) + " is less than width " +
                             std::to_string(m.width()) + " x " + std::to_string(bpp) +
                             " bytes per pixel"));
  const std::uint64_t need = static_cast<std::uint64_t>(m.step()) * m.height();
  if (m.data().size() != need)
    return fail(at(what, "data has " + std::to_string(m.data().size()) + " bytes, step " +
                             std::to_string(m.step()) + " x height " +
                             std::to_string(m.height()) + " needs " + std::to_string(need)));
  return {};
}

Status validate(const PointCloud& m, std::string_view what) {
  const std::size_t n = m.num_points();
  if (m.xyz().size() != 3 * n)
    return fail(at(what, "xyz has " + std::to_string(m.xyz().size()) + " values, num_points " +
                             std::to_string(n) + " needs " + std::to_string(3 * n)));
  auto check = [&](std::size_t size, const char* name) -> Status {
    if (size != 0 && size != n)
      return fail(at(what, std::string(name) + " has " + std::to_string(size) +
                               " values, expected 0 or num_points " + std::to_string(n)));
    return {};
  };
  if (auto s = check(m.intensity().size(), "intensity"); !s) return s;
  if (auto s = check(m.ring().size(), "ring"); !s) return s;
  if (auto s = check(m.time_offset_ns().size(), "time_offset_ns"); !s) return s;
  return {};
}

Status validate(const RigCalibration& m, std::string_view what) {
  if (m.cameras().empty()) return fail(at(what, "no cameras"));
  std::set<std::string> names;
  for (std::size_t i = 0; i < m.cameras().size(); ++i) {
    const auto& c = m.cameras()[i];
    const std::string where = "cameras[" + std::to_string(i) + "]";
    const std::string name = c.name().to_string();
    if (name.empty()) return fail(at(what, where + ".name is empty"));
    if (!names.insert(name).second) return fail(at(what, where + ".name '" + name + "' repeats"));
    if (c.model().to_string().empty()) return fail(at(what, where + ".model is empty"));
    if (c.width() == 0 || c.height() == 0) return fail(at(what, where + " has no image size"));
    for (std::size_t p = 0; p < c.params().size(); ++p)
      if (!finite(c.params()[p]))
        return fail(at(what, where + ".params[" + std::to_string(p) + "] is not finite"));
    if (auto s = validate(c.T_rig_cam(), std::string(what) + ": " + where + ".T_rig_cam"); !s)
      return s;
    if (!(c.max_fov_rad() >= 0) || !(c.valid_circle_radius() >= 0))
      return fail(at(what, where + ": max_fov_rad and valid_circle_radius must be >= 0"));
  }
  if (m.has_lidar()) {
    if (auto s = validate(m.lidar().T_rig_lidar(), std::string(what) + ": lidar.T_rig_lidar"); !s)
      return s;
  }
  return {};
}

Status validate(const FeatureSet& m, std::string_view what) {
  for (std::size_t i = 0; i < m.features().size(); ++i) {
    const auto& f = m.features()[i];
    const std::string where = "features[" + std::to_string(i) + "]";
    if (!finite(f.u()) || !finite(f.v())) return fail(at(what, where + " pixel is not finite"));
    const auto& b = f.bearing_cam();
    const double n = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
    if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-3)
      return fail(at(what, where + ".bearing_cam has norm " + std::to_string(n) + ", not 1"));
    if (!f.descriptor().empty() && f.descriptor().size() != 32)
      return fail(at(what, where + ".descriptor has " + std::to_string(f.descriptor().size()) +
                               " bytes, expected 0 or 32"));
  }
  return {};
}

Status validate(const DepthSet& m, std::string_view what) {
  for (std::size_t i = 0; i < m.depths().size(); ++i) {
    const auto& d = m.depths()[i];
    const std::string where = "depths[" + std::to_string(i) + "]";
    if (static_cast<std::uint32_t>(d.status()) > static_cast<std::uint32_t>(DEPTH_OCCLUSION_EDGE))
      return fail(at(what, where + ".status " + std::to_string(static_cast<std::uint32_t>(d.status())) +
                               " is not a DepthStatus"));
    if (d.status() == DEPTH_OK && !(d.range_m() > 0 && std::isfinite(d.range_m()) &&
                                    d.sigma_m() > 0 && std::isfinite(d.sigma_m())))
      return fail(at(what, where + ": DEPTH_OK needs finite range_m > 0 and sigma_m > 0"));
  }
  return {};
}

Status validate(const RigPose& m, std::string_view what) {
  if (auto s = validate(m.T_world_rig(), std::string(what) + ": T_world_rig"); !s) return s;
  if (static_cast<std::uint32_t>(m.state()) > static_cast<std::uint32_t>(TRACKING_DEGRADED))
    return fail(at(what, "state " + std::to_string(static_cast<std::uint32_t>(m.state())) +
                             " is not a TrackingState"));
  for (double c : m.covariance())
    if (!finite(c)) return fail(at(what, "covariance is not finite"));
  return {};
}

}  // namespace omnislam::msg
