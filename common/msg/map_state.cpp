#include "common/msg/map_state.hpp"

namespace omnislam::msg {

void MapState::apply(const MapPoints& m) {
  if (m.full_snapshot()) points_.clear();
  for (const auto& p : m.points()) {
    points_[p.id()] = Point{static_cast<float>(p.p_world().x()), static_cast<float>(p.p_world().y()),
                            static_cast<float>(p.p_world().z()), p.sigma_m(), p.from_lidar()};
  }
  for (auto id : m.removed_ids()) points_.erase(id);
  version_ = m.map_version();
  stamp_ns_ = m.stamp_ns();
}

}  // namespace omnislam::msg
