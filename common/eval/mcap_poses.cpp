#include "common/eval/mcap_poses.hpp"

#include <algorithm>

#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/rig_calibration.hpp"

namespace omnislam::eval {

Result<Trajectory> read_mcap_rig_poses(const std::string& path, const ReadOptions& options, const std::string& topic) {
  mcap::ReaderOptions ro;
  std::vector<std::string> warnings;
  ro.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  auto reader = mcap::Reader::open(path, ro);
  if (!reader) return reader.error();
  Trajectory t;
  t.source = path;
  t.has_stamps = true;
  std::size_t samples = 0;
  while (true) {
    auto m = (*reader)->next();
    if (!m) return m.error();
    if (!*m) break;
    const auto& ch = (*reader)->channels().at((*m)->channel_id);
    if (ch.topic != topic) continue;
    ++samples;
    auto p = msg::decode<msg::RigPose>((*m)->data, path + " " + topic);
    if (!p) return p.error();
    if (p->state() == msg::TRACKING_INITIALISING) continue;
    auto T = msg::from_msg(p->T_world_rig(), path + " " + topic + " T_world_rig");
    if (!T) return T.error();
    t.poses.push_back({p->trace().exposure_ns(), *T});
  }
  if (samples == 0) return fail(path + ": no " + topic + " messages (RigPose) in the recording");
  if (t.poses.empty()) return fail(path + ": every RigPose on " + topic + " is still initialising");
  std::stable_sort(t.poses.begin(), t.poses.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
  std::vector<StampedPose> kept;
  for (const auto& p : t.poses) {
    if (!kept.empty() && kept.back().stamp == p.stamp) {
      if (!options.allow_duplicate_stamps)
        return fail(path + ": two RigPoses for stamp " + std::to_string(p.stamp) +
                    " ns (a restarted optimiser re-publishing?); allow duplicate stamps to keep the first");
      ++t.dropped_duplicates;
      continue;
    }
    kept.push_back(p);
  }
  t.poses = std::move(kept);
  t.warnings = std::move(warnings);  // a damaged chunk, a file cut short: shown with the result
  return t;
}

namespace {
Result<Trajectory> read_default_topic(const std::string& path, const ReadOptions& options) {
  return read_mcap_rig_poses(path, options);
}
}  // namespace

void install_mcap_reader() { set_mcap_trajectory_reader(&read_default_topic); }

}  // namespace omnislam::eval
