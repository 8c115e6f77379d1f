#include "common/camera/unprojection_table.hpp"

#include <cassert>
#include <cmath>
#include <cstdint>
#include <vector>

#include "common/camera/camera.hpp"

namespace omnislam {

UnprojectionTable::UnprojectionTable(const Camera& camera, double step_px)
    : step_(step_px), inv_step_(1.0 / step_px) {
  assert(step_px > 0.0);
  nu_ = static_cast<int>(std::ceil(camera.width() / step_px)) + 1;
  nv_ = static_cast<int>(std::ceil(camera.height() / step_px)) + 1;
  const size_t count = static_cast<size_t>(nu_) * nv_;
  bearings_.resize(count);
  trusted_.assign((count + 63) / 64, 0);
  std::vector<std::uint8_t> valid(count, 0);  // node unprojects (only while building)
  // Nodes exactly on the far border may lie a hair outside the image; the
  // model (not the image test) decides their validity so that cells at the
  // border interpolate; Camera::unproject_fast checks the image itself.
  camera.model().visit([&](const auto& model) {
    for (int j = 0; j < nv_; ++j) {
      for (int i = 0; i < nu_; ++i) {
        const Eigen::Vector2d uv(-0.5 + i * step_, -0.5 + j * step_);
        Eigen::Vector3d b;
        const size_t n = static_cast<size_t>(j) * nu_ + i;
        const bool ok = model.unproject_bearing(uv, &b);
        valid[n] = ok ? 1 : 0;
        bearings_[n] = ok ? Eigen::Vector3f(b.cast<float>()) : Eigen::Vector3f::Zero();
      }
    }
    // Trust a cell when its four nodes are valid and the interpolation is
    // within kTrustPx at the centre and the four edge midpoints.
    const float checks[5][2] = {{0.5f, 0.5f}, {0.5f, 0.f}, {0.f, 0.5f}, {0.5f, 1.f}, {1.f, 0.5f}};
    size_t trusted = 0, cells = 0;
    for (int j = 0; j + 1 < nv_; ++j) {
      for (int i = 0; i + 1 < nu_; ++i) {
        ++cells;
        const size_t n00 = static_cast<size_t>(j) * nu_ + i;
        if (!(valid[n00] && valid[n00 + 1] && valid[n00 + nu_] && valid[n00 + nu_ + 1])) continue;
        bool ok = true;
        for (const auto& c : checks) {
          const Eigen::Vector2d uv(-0.5 + (i + c[0]) * step_, -0.5 + (j + c[1]) * step_);
          Eigen::Vector2d back;
          ok = ok && model.project(interpolate(n00, c[0], c[1]), &back) &&
               (back - uv).norm() <= kTrustPx;
        }
        if (ok) {
          trusted_[n00 >> 6] |= std::uint64_t{1} << (n00 & 63);
          ++trusted;
        }
      }
    }
    trusted_fraction_ = cells ? static_cast<double>(trusted) / cells : 0.0;
  });
}

}  // namespace omnislam
