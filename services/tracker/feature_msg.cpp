#include "services/tracker/feature_msg.hpp"

namespace omnislam::tracker_service {

msg::FeatureSet to_msg(const tracking::TrackerFrame& frame, const msg::Trace& trace) {
  msg::FeatureSet m;
  m.trace(trace);
  m.camera_index(static_cast<std::uint32_t>(frame.camera_index));
  m.image_width(static_cast<std::uint32_t>(frame.width));
  m.image_height(static_cast<std::uint32_t>(frame.height));
  m.quota(frame.quota);
  m.num_candidates(frame.num_candidates);
  auto& out = m.features();
  out.reserve(frame.features.size());
  for (const auto& f : frame.features) {
    msg::Feature g;
    g.id(f.id);
    g.u(f.u);
    g.v(f.v);
    g.bearing_cam({f.bearing_cam.x(), f.bearing_cam.y(), f.bearing_cam.z()});
    g.age(f.age);
    g.score(f.score);
    if (f.has_descriptor) g.descriptor(std::vector<std::uint8_t>(f.descriptor.begin(), f.descriptor.end()));
    out.push_back(std::move(g));
  }
  return m;
}

msg::FeatureSet empty_feature_set(const msg::Trace& trace, int camera_index, int width, int height,
                                  std::uint32_t quota) {
  msg::FeatureSet m;
  m.trace(trace);
  m.camera_index(static_cast<std::uint32_t>(camera_index));
  m.image_width(static_cast<std::uint32_t>(width));
  m.image_height(static_cast<std::uint32_t>(height));
  m.quota(quota);
  return m;
}

}  // namespace omnislam::tracker_service
