// Per-camera look-up table for unprojection: unit bearings on a regular pixel
// grid, bilinearly interpolated and renormalised. Built once at start from the
// exact (iterative) inverse; a query whose four grid nodes are not all valid
// reports false so the caller can fall back to the exact inverse.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace omnislam {

class Camera;

class UnprojectionTable {
 public:
  /// Grid nodes at u = -0.5 + i * step, v = -0.5 + j * step covering the image.
  UnprojectionTable(const Camera& camera, double step_px);

  double step_px() const { return step_; }
  int nodes_u() const { return nu_; }
  int nodes_v() const { return nv_; }
  size_t memory_bytes() const { return nodes_.size() * sizeof(Node); }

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
    const Node* n00 = &nodes_[static_cast<size_t>(j) * nu_ + i];
    const Node* n10 = n00 + 1;
    const Node* n01 = n00 + nu_;
    const Node* n11 = n01 + 1;
    if ((n00->valid & n10->valid & n01->valid & n11->valid) == 0) return false;
    const float w00 = (1.f - a) * (1.f - b), w10 = a * (1.f - b), w01 = (1.f - a) * b,
                w11 = a * b;
    const Eigen::Vector3f v = w00 * n00->bearing + w10 * n10->bearing + w01 * n01->bearing +
                              w11 * n11->bearing;
    *bearing_cam = v.cast<double>().normalized();
    return true;
  }

 private:
  struct Node {
    Eigen::Vector3f bearing;
    std::uint32_t valid;  // 1 or 0; 16-byte nodes
  };
  std::vector<Node> nodes_;
  int nu_ = 0;
  int nv_ = 0;
  double step_ = 1.0;
  double inv_step_ = 1.0;
};

}  // namespace omnislam
