// Per-camera look-up table for unprojection: unit bearings on a regular pixel
// grid, bilinearly interpolated and renormalised. Built once at start from the
// exact (iterative) inverse. Each grid cell is checked at build time: the
// interpolated bearing at its centre and edge midpoints, projected exactly,
// must land within kTrustPx of the pixel. Cells that fail (next to the rim of
// the field of view, where the bearing changes fast per pixel) and cells with
// an invalid corner make lookup() report false, so the caller falls back to
// the exact inverse.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace omnislam {

class Camera;

class UnprojectionTable {
 public:
  /// Largest error (px) accepted at a cell's check points.
  static constexpr double kTrustPx = 0.006;

  /// Grid nodes at u = -0.5 + i * step, v = -0.5 + j * step covering the image.
  UnprojectionTable(const Camera& camera, double step_px);

  double step_px() const { return step_; }
  int nodes_u() const { return nu_; }
  int nodes_v() const { return nv_; }
  size_t memory_bytes() const {
    return bearings_.size() * sizeof(Eigen::Vector3f) + trusted_.size() * sizeof(std::uint64_t);
  }
  /// Fraction of cells served from the table (the rest fall back).
  double trusted_fraction() const { return trusted_fraction_; }

  /// Interpolated bearing; false when uv is off the grid or next to an
  /// invalid node.
  bool lookup(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing_cam) const {
    const double fu = (uv[0] + 0.5) * inv_step_;
    const double fv = (uv[1] + 0.5) * inv_step_;
    if (!(fu >= 0.0 && fv >= 0.0)) return false;
    const int i = static_cast<int>(fu);
    const int j = static_cast<int>(fv);
    if (i >= nu_ - 1 || j >= nv_ - 1) return false;
    const float a = static_cast<float>(fu - i);
    const float b = static_cast<float>(fv - j);
    const size_t n00 = static_cast<size_t>(j) * nu_ + i;
    if (((trusted_[n00 >> 6] >> (n00 & 63)) & 1u) == 0) return false;
    *bearing_cam = interpolate(n00, a, b);
    return true;
  }

 private:
  Eigen::Vector3d interpolate(size_t n00, float a, float b) const {
    const Eigen::Vector3f* p00 = &bearings_[n00];
    const Eigen::Vector3f* p01 = p00 + nu_;
    const float w00 = (1.f - a) * (1.f - b), w10 = a * (1.f - b), w01 = (1.f - a) * b,
                w11 = a * b;
    const Eigen::Vector3f v = w00 * p00[0] + w10 * p00[1] + w01 * p01[0] + w11 * p01[1];
    return v.cast<double>().normalized();
  }

  // Per node (row-major, nu_ x nv_): its bearing (12 bytes; zero when the
  // node does not unproject), and one bit per cell (the cell with this node
  // top-left) "trusted" -- 12 bytes and a bit instead of a 16-byte node
  // with flags: 22.9 instead of 30.4 MiB at 1616x1232, same bearings.
  std::vector<Eigen::Vector3f> bearings_;
  std::vector<std::uint64_t> trusted_;
  int nu_ = 0;
  int nv_ = 0;
  double step_ = 1.0;
  double inv_step_ = 1.0;
  double trusted_fraction_ = 0.0;
};

}  // namespace omnislam
