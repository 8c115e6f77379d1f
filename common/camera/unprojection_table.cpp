#include "common/camera/unprojection_table.hpp"

#include <cassert>
#include <cmath>

#include "common/camera/camera.hpp"

namespace omnislam {

UnprojectionTable::UnprojectionTable(const Camera& camera, double step_px)
    : step_(step_px), inv_step_(1.0 / step_px) {
  assert(step_px > 0.0);
  nu_ = static_cast<int>(std::ceil(camera.width() / step_px)) + 1;
  nv_ = static_cast<int>(std::ceil(camera.height() / step_px)) + 1;
  nodes_.resize(static_cast<size_t>(nu_) * nv_);
  // Nodes exactly on the far border may lie a hair outside the image; the
  // model (not the image test) decides their validity so that cells at the
  // border interpolate; Camera::unproject_fast checks the image itself.
  camera.model().visit([&](const auto& model) {
    for (int j = 0; j < nv_; ++j) {
      for (int i = 0; i < nu_; ++i) {
        const Eigen::Vector2d uv(-0.5 + i * step_, -0.5 + j * step_);
        Eigen::Vector3d b;
        Node& n = nodes_[static_cast<size_t>(j) * nu_ + i];
        const bool ok = model.unproject_bearing(uv, &b);
        n.valid = ok ? 1u : 0u;
        n.bearing = ok ? Eigen::Vector3f(b.cast<float>()) : Eigen::Vector3f::Zero();
      }
    }
  });
}

}  // namespace omnislam
