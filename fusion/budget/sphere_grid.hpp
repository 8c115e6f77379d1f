// Bucketing and neighbour search on the unit sphere (rig frame).
//
// SphereGrid: `rows` bands of equal height in z (so of equal area), each cut
// into columns of about the band's height in angle (round(pi rows cos(lat))
// at the band's centre, at least 1): about 2.5 rows^2 cells of ~2/rows rad.
// No trigonometry but one atan2 per bearing.
//
// BearingIndex: a dense voxel grid over [-1, 1]^3 for unit vectors whose
// voxel side is at least the chord of `radius_rad`, so that every vector
// within that angle of a query lies in the query's voxel or one of its 26
// neighbours; a query visits only the voxels its box +- chord touches.
// Items are inserted one by one and visited per query.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace omnislam::budget {

class SphereGrid {
 public:
  explicit SphereGrid(int rows = 16);
  int rows() const { return rows_; }
  int num_cells() const { return row_start_.back(); }
  /// The cell of a unit vector (any finite vector is accepted; z is clamped).
  int cell(const Eigen::Vector3f& b) const;
  int columns(int row) const { return row_start_[row + 1] - row_start_[row]; }

 private:
  int rows_;
  std::vector<int> row_start_;  ///< rows_ + 1 entries
};

class BearingIndex {
 public:
  /// An empty index whose neighbourhood covers `radius_rad` (at most 64 voxels per axis).
  explicit BearingIndex(double radius_rad);
  void clear();
  void insert(const Eigen::Vector3f& b, int item);
  /// Calls f(item) for every inserted item that may lie within radius_rad of b.
  template <class F>
  void visit(const Eigen::Vector3f& b, F&& f) const {
    // Only the voxels the box b +- chord touches (usually one).
    const int x0 = coord(b.x() - chord_), x1 = coord(b.x() + chord_);
    const int y0 = coord(b.y() - chord_), y1 = coord(b.y() + chord_);
    const int z0 = coord(b.z() - chord_), z1 = coord(b.z() + chord_);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          for (int e = head_[(z * n_ + y) * n_ + x]; e >= 0; e = next_[e]) f(items_[e]);
  }

 private:
  int coord(float v) const {
    const int i = static_cast<int>((v + 1.0f) * inv_side_);
    return i < 0 ? 0 : (i >= n_ ? n_ - 1 : i);
  }
  int n_ = 1;
  float inv_side_ = 0.5f;
  float chord_ = 0;           ///< chord of radius_rad (+ a float margin)
  std::vector<int> head_;     ///< per voxel: last entry, -1 = none
  std::vector<int> next_;     ///< per entry: previous entry in its voxel
  std::vector<int> items_;    ///< per entry: the item
  std::vector<int> touched_;  ///< voxels to reset in clear()
};

}  // namespace omnislam::budget
