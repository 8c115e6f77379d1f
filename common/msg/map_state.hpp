// The local map as the estimator's MapPoints messages describe it: a full
// snapshot replaces it, a delta updates or adds its points and then drops
// its removed_ids. The one copy kept by every consumer that renders the map
// (the live view's live/map, the ROS 2 bridge's PointCloud2).
#pragma once

#include <cstdint>
#include <map>

#include "common/msg/messages.hpp"

namespace omnislam::msg {

class MapState {
 public:
  struct Point {
    float x = 0, y = 0, z = 0;  ///< p_world [m] (map units when up to scale)
    float sigma_m = 0;          ///< 1-sigma position uncertainty [m]
    bool from_lidar = false;    ///< initialised from LiDAR depth
  };

  void apply(const MapPoints& m);

  /// By point id.
  const std::map<std::uint64_t, Point>& points() const { return points_; }
  std::size_t size() const { return points_.size(); }
  std::uint64_t version() const { return version_; }    ///< map_version of the last message
  std::int64_t stamp_ns() const { return stamp_ns_; }   ///< stamp_ns of the last message

 private:
  std::map<std::uint64_t, Point> points_;
  std::uint64_t version_ = 0;
  std::int64_t stamp_ns_ = 0;
};

}  // namespace omnislam::msg
