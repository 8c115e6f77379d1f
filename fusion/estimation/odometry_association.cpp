// Association: features to map points by feature id, and re-finding map
// points by ORB descriptor for features whose id is new (a track that the
// tracker lost and found again under a new id).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include "fusion/estimation/panoramic_odometry.hpp"

namespace omnislam::estimation {

PanoramicOdometry::Association PanoramicOdometry::associate(const std::vector<FrameFeature>& features) const {
  Association a;
  for (std::size_t i = 0; i < features.size(); ++i) {
    const auto it = map_.find(features[i].feature_id);
    if (it == map_.end()) continue;
    BearingObservation o;
    o.camera_index = features[i].camera_index;
    o.feature_id = features[i].feature_id;
    o.bearing_cam = features[i].bearing_cam;
    o.p_world = it->second.p_world;
    a.obs.push_back(o);
    a.feature.push_back(i);
  }
  return a;
}

namespace {
int hamming(const std::array<std::uint8_t, 32>& a, const std::array<std::uint8_t, 32>& b) {
  int d = 0;
  for (std::size_t i = 0; i < 32; i += 8) {
    std::uint64_t x = 0, y = 0;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    d += __builtin_popcountll(x ^ y);
  }
  return d;
}
}  // namespace

std::size_t PanoramicOdometry::refind_by_descriptor(const std::vector<FrameFeature>& features,
                                                    const Eigen::Isometry3d& T_pred) {
  std::unordered_set<std::uint64_t> ids_now;
  for (const FrameFeature& f : features) ids_now.insert(f.feature_id);
  std::vector<std::size_t> query;  // features without an id match, with a descriptor
  for (std::size_t i = 0; i < features.size(); ++i)
    if (features[i].has_descriptor && !map_.count(features[i].feature_id)) query.push_back(i);
  if (query.empty()) return 0;
  // Candidates: map points with a descriptor not observed by id now, as
  // predicted unit bearings per camera.
  struct Candidate {
    std::uint64_t id;
    const OdometryMapPoint* mp;
  };
  std::vector<Candidate> cands;
  for (const auto& [id, mp] : map_)
    if (mp.has_descriptor && !ids_now.count(id)) cands.push_back({id, &mp});
  if (cands.empty()) return 0;
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) { return a.id < b.id; });
  std::vector<std::vector<Eigen::Vector3d>> predicted(T_rig_cam_.size());
  for (std::size_t c = 0; c < T_rig_cam_.size(); ++c) {
    const Eigen::Isometry3d T_cam_world = (T_pred * T_rig_cam_[c]).inverse();
    predicted[c].reserve(cands.size());
    for (const Candidate& cd : cands) predicted[c].push_back((T_cam_world * cd.mp->p_world).normalized());
  }
  const double cos_window = std::cos(options_.refind_window_rad);
  // Best match per feature (ratio test), then one feature per map point (lowest distance).
  struct Match {
    std::size_t feature, cand;
    int distance;
  };
  std::vector<Match> matches;
  for (std::size_t qi : query) {
    const FrameFeature& f = features[qi];
    // Candidates in the window; the ratio test ignores candidates predicted
    // within a quarter window of the best (duplicates of one point, e.g.
    // from two cameras' tracks).
    std::vector<std::pair<int, std::size_t>> in_window;
    const auto& pred = predicted[f.camera_index];
    for (std::size_t j = 0; j < cands.size(); ++j)
      if (pred[j].dot(f.bearing_cam) >= cos_window)
        in_window.push_back({hamming(f.descriptor, cands[j].mp->descriptor), j});
    if (in_window.empty()) continue;
    const auto best_it = std::min_element(in_window.begin(), in_window.end());
    const int best = best_it->first;
    const std::size_t best_c = best_it->second;
    const double cos_same = std::cos(0.25 * options_.refind_window_rad);
    int second = 257;
    for (const auto& [d, j] : in_window)
      if (j != best_c && pred[j].dot(pred[best_c]) < cos_same) second = std::min(second, d);
    if (best > options_.refind_max_hamming) continue;
    if (second <= 256 && !(static_cast<double>(best) < options_.refind_ratio * static_cast<double>(second))) continue;
    matches.push_back({qi, best_c, best});
  }
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) {
    return a.distance != b.distance ? a.distance < b.distance : a.feature < b.feature;
  });
  std::unordered_set<std::size_t> taken;
  std::size_t n = 0;
  for (const Match& m : matches) {
    if (!taken.insert(m.cand).second) continue;
    const std::uint64_t old_id = cands[m.cand].id;
    const std::uint64_t new_id = features[m.feature].feature_id;
    auto node = map_.extract(old_id);
    node.key() = new_id;
    node.mapped().feature_id = new_id;
    node.mapped().camera_index = features[m.feature].camera_index;
    map_.insert(std::move(node));
    tracks_.erase(new_id);
    ++n;
  }
  return n;
}

}  // namespace omnislam::estimation
