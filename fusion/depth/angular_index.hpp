// Angular neighbourhood search over unit bearings (one camera's LiDAR
// points): every point whose bearing is within an angle of a query bearing.
// Two implementations with the same answers (the test checks them against a
// brute-force scan):
// - a uniform grid on the camera's stereographic plane s = (x, y) / (1 + z):
//   no trigonometry per point, conformal (a cone maps to a disc exactly), and
//   defined for every direction except straight behind the camera, so it
//   works for fisheyes beyond 180 deg;
// - a FLANN kd-tree on the unit vectors (radius search on the chord).
// FLANN stays inside angular_index.cpp.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace omnislam::depth {

class AngularIndex {
 public:
  virtual ~AngularIndex() = default;
  /// Appends to `out` the indices (into the bearings given at build time) of
  /// every bearing b with |b - query|^2 <= 4 sin^2(radius / 2) (i.e. angle <=
  /// radius). `query` must be a unit vector.
  virtual void query(const Eigen::Vector3f& query, double radius_rad,
                     std::vector<std::uint32_t>* out) const = 0;
};

/// Grid over bearings whose angle from +z is at most `max_angle_rad` (others
/// are not indexed; clamped to 175 deg). `cell_rad` is the cell size in
/// radians near the optical axis (about half the query radius is a good
/// choice); the grid has at most 512 x 512 cells. `reuse` (optional): an
/// index no longer needed; a grid's buffers are reused (same answers).
std::unique_ptr<AngularIndex> make_grid_index(const std::vector<Eigen::Vector3f>& bearings,
                                              double cell_rad, double max_angle_rad,
                                              std::unique_ptr<AngularIndex> reuse = nullptr);
/// FLANN kd-tree (single index, exact radius search) over all bearings.
std::unique_ptr<AngularIndex> make_kdtree_index(const std::vector<Eigen::Vector3f>& bearings);

}  // namespace omnislam::depth
