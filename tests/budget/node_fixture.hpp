// Messages for the BudgetNode tests: a ring rig as a Rig / RigCalibration,
// FeatureSets and DepthSets from the synthetic scene, a recording sink.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/camera/camera_model.hpp"
#include "common/msg/trace.hpp"
#include "services/budget_manager/budget_node.hpp"
#include "tests/budget/synthetic.hpp"

namespace omnislam::budget::testing {

inline constexpr TimeNs kT0 = 1'700'000'000'000'000'000;
inline constexpr TimeNs kFrameNs = 100'000'000;

inline Rig make_rig(int n, bool lidar = true) {
  Rig rig;
  auto model = make_camera_model("kannala-brandt", {300, 300, 319.5, 239.5, 0, 0, 0, 0});
  for (const auto& T : ring_rig(n)) {
    RigCamera c;
    c.name = "cam" + std::to_string(rig.cameras.size());
    c.camera = Camera(*model, 640, 480);
    c.T_rig_cam = T;
    rig.cameras.push_back(c);
  }
  if (lidar) rig.lidar = RigLidar{"lidar0", Eigen::Isometry3d::Identity()};
  return rig;
}

inline msg::FeatureSet feature_set(const CameraCandidates& cc, int camera, TimeNs stamp, std::uint32_t seq) {
  msg::FeatureSet fs;
  fs.trace().exposure_ns(stamp);
  fs.trace().frame_seq(seq);
  msg::add_stage(fs.trace(), "tracker" + std::to_string(camera), stamp + 5'000'000);
  fs.camera_index(static_cast<std::uint32_t>(camera));
  fs.image_width(640);
  fs.image_height(480);
  fs.num_candidates(cc.num_live);
  fs.quota(static_cast<std::uint32_t>(cc.candidates.size()));
  for (std::size_t i = 0; i < cc.candidates.size(); ++i) {
    const Candidate& k = cc.candidates[i];
    msg::Feature f;
    f.id(k.id);
    f.u(static_cast<float>(10 + i % 600));
    f.v(static_cast<float>(10 + i / 600));
    f.bearing_cam({k.bearing_cam.x(), k.bearing_cam.y(), k.bearing_cam.z()});
    f.age(k.age);
    f.score(k.score);
    if (i % 3 == 0) f.descriptor(std::vector<std::uint8_t>(32, static_cast<std::uint8_t>(i)));
    fs.features().push_back(f);
  }
  return fs;
}

/// DepthSet for a FeatureSet made by feature_set(): DEPTH_OK where the
/// candidate has depth, otherwise alternating NO_RETURN / TOO_SPARSE.
inline msg::DepthSet depth_set(const CameraCandidates& cc, int camera, TimeNs stamp, std::uint32_t seq) {
  msg::DepthSet ds;
  ds.trace().exposure_ns(stamp);
  ds.trace().frame_seq(seq);
  msg::add_stage(ds.trace(), "depth", stamp + 8'000'000);
  ds.camera_index(static_cast<std::uint32_t>(camera));
  ds.scan_stamp_ns(stamp - 20'000'000);
  for (std::size_t i = 0; i < cc.candidates.size(); ++i) {
    const Candidate& k = cc.candidates[i];
    msg::FeatureDepth d;
    d.feature_id(k.id);
    if (k.depth_ok) {
      d.status(msg::DEPTH_OK);
      d.range_m(k.range_m);
      d.sigma_m(0.01f + 0.002f * k.range_m);
      d.support(12);
    } else {
      d.status(i % 2 ? msg::DEPTH_NO_RETURN : msg::DEPTH_TOO_SPARSE);
      d.range_m(i % 2 ? 0.0f : 7.0f);  // garbage range with a non-OK status must not pass through
      d.sigma_m(0);
    }
    ds.depths().push_back(d);
  }
  return ds;
}

struct RecordingSink {
  std::map<std::string, std::uint64_t> counters;  ///< totals (NodeSink::count adds)
  std::map<std::string, std::uint64_t> gauges;    ///< latest values
  std::vector<std::string> warnings;
  NodeSink sink() {
    NodeSink s;
    s.count = [this](const std::string& c, std::uint64_t n) { counters[c] += n; };
    s.gauge = [this](const std::string& c, std::uint64_t v) { gauges[c] = v; };
    s.warn = [this](const std::string& m) { warnings.push_back(m); };
    return s;
  }
  std::uint64_t operator[](const std::string& c) const {
    auto it = counters.find(c);
    return it == counters.end() ? 0 : it->second;
  }
  bool warned(const std::string& part) const {
    for (const auto& w : warnings)
      if (w.find(part) != std::string::npos) return true;
    return false;
  }
};

}  // namespace omnislam::budget::testing
