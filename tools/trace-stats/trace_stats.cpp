#include "tools/trace-stats/trace_stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"

namespace omnislam::trace_stats {

std::int64_t percentile(const std::vector<std::int64_t>& sorted, double p) {
  const auto n = static_cast<double>(sorted.size());
  auto rank = static_cast<std::int64_t>(std::ceil(p / 100.0 * n));
  rank = std::clamp<std::int64_t>(rank, 1, static_cast<std::int64_t>(sorted.size()));
  return sorted[static_cast<std::size_t>(rank - 1)];
}

Stats stats_of(std::vector<std::int64_t> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.p50_ns = percentile(v, 50);
  s.p90_ns = percentile(v, 90);
  s.p99_ns = percentile(v, 99);
  s.max_ns = v.back();
  s.min_ns = v.front();
  __int128 sum = 0;
  for (auto x : v) sum += x;
  s.mean_ns = static_cast<std::int64_t>(sum / static_cast<__int128>(v.size()));
  return s;
}

namespace {

// Camera index of "omnislam/cam/<i>/<kind>", -1 otherwise.
int camera_of(const std::string& topic, const std::string& kind) {
  const std::string head = "omnislam/cam/", tail = "/" + kind;
  if (topic.size() <= head.size() + tail.size() || topic.compare(0, head.size(), head) != 0 ||
      topic.compare(topic.size() - tail.size(), tail.size(), tail) != 0)
    return -1;
  const std::string digits = topic.substr(head.size(), topic.size() - head.size() - tail.size());
  if (digits.empty() || digits.size() > 3 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stoi(digits);
}

std::optional<std::int64_t> stage_stamp(const msg::Trace& t, const std::string& name) {
  for (const auto& s : t.stages())
    if (s.stage().to_string() == name) return s.stamp_ns();
  return std::nullopt;
}
std::optional<std::int64_t> last_stamp(const msg::Trace& t) {
  if (t.stages().empty()) return std::nullopt;
  return t.stages().back().stamp_ns();
}

const char* state_name(msg::TrackingState s) {
  switch (s) {
    case msg::TRACKING_INITIALISING: return "initialising";
    case msg::TRACKING_METRIC: return "metric";
    case msg::TRACKING_UP_TO_SCALE: return "up_to_scale";
    case msg::TRACKING_LOST: return "lost";
    case msg::TRACKING_RELOCALISED: return "relocalised";
    case msg::TRACKING_DEGRADED: return "degraded";
  }
  return "unknown";
}

struct PoseRow {
  std::optional<std::int64_t> source, budget, pose;
};
struct CameraRow {
  std::optional<std::int64_t> published, tracked, depth;
};

}  // namespace

Result<Report> analyse(const std::string& path, const Options& options) {
  mcap::ReaderOptions ro;
  std::vector<std::string> warnings;
  ro.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  auto reader = mcap::Reader::open(path, ro);
  if (!reader) return reader.error();
  Report r;
  r.recording = path;
  std::map<std::uint64_t, PoseRow> poses;                       // frame_seq ->
  std::map<std::uint64_t, std::map<int, CameraRow>> frames;     // frame_seq -> camera ->
  std::map<int, std::size_t> image_count, feature_count, depth_count;
  std::size_t pose_samples = 0;
  while (true) {
    auto m = (*reader)->next();
    if (!m) return m.error();
    if (!*m) break;
    const auto& topic = (*reader)->channels().at((*m)->channel_id).topic;
    const std::string what = path + " " + topic;
    if (topic == options.pose_topic) {
      ++pose_samples;
      auto p = msg::decode<msg::RigPose>((*m)->data, what);
      if (!p) return p.error();
      const std::uint64_t k = p->trace().frame_seq();
      if (poses.count(k)) {
        ++r.duplicate_poses;
        continue;
      }
      ++r.poses_by_state[state_name(p->state())];
      poses[k] = {stage_stamp(p->trace(), "replayer"), stage_stamp(p->trace(), "budget"),
                  stage_stamp(p->trace(), "optimiser")};
    } else if (int c = camera_of(topic, "image"); c >= 0) {
      ++image_count[c];  // counted, not decoded (a full-size image is 6 MB)
    } else if (int c = camera_of(topic, "features"); c >= 0) {
      auto f = msg::decode<msg::FeatureSet>((*m)->data, what);
      if (!f) return f.error();
      ++feature_count[c];
      CameraRow& row = frames[f->trace().frame_seq()][c];
      row.published = stage_stamp(f->trace(), "replayer");
      row.tracked = last_stamp(f->trace());
    } else if (int c = camera_of(topic, "depth"); c >= 0) {
      auto d = msg::decode<msg::DepthSet>((*m)->data, what);
      if (!d) return d.error();
      ++depth_count[c];
      frames[d->trace().frame_seq()][c].depth = last_stamp(d->trace());
    }
  }
  if (pose_samples == 0) return fail(path + ": no RigPose on " + options.pose_topic + " in the recording");
  r.poses = poses.size();

  // Frames published.
  if (options.frames_published) {
    r.frames_published = *options.frames_published;
    r.frames_published_from = "option";
  } else if (!image_count.empty()) {
    for (const auto& [c, n] : image_count) r.frames_published = std::max<std::uint64_t>(r.frames_published, n);
    r.frames_published_from = "images";
  } else if (!frames.empty()) {
    std::set<std::uint64_t> seqs;
    for (const auto& [k, cams] : frames)
      for (const auto& [c, row] : cams)
        if (row.tracked) seqs.insert(k);
    r.frames_published = seqs.size();
    r.frames_published_from = "features";
    r.notes.push_back("frames published counted from the FeatureSets (images not recorded, no --frames-published): "
                      "a frame no tracker answered is not counted");
  } else {
    r.frames_published = poses.size();
    r.frames_published_from = "poses";
    r.notes.push_back("frames published = poses (no images or FeatureSets recorded, no --frames-published)");
  }
  for (std::uint64_t k = 0; k < r.frames_published; ++k)
    if (!poses.count(k)) r.missing_frames.push_back(k);

  // Throughput.
  std::vector<std::int64_t> pose_stamps;
  for (const auto& [k, p] : poses)
    if (p.pose) pose_stamps.push_back(*p.pose);
  std::sort(pose_stamps.begin(), pose_stamps.end());
  if (pose_stamps.size() >= 2) {
    const std::int64_t span = pose_stamps.back() - pose_stamps.front();
    r.pose_span_s = static_cast<double>(span) * 1e-9;
    if (span > 0) r.sustained_hz = static_cast<double>(pose_stamps.size() - 1) / r.pose_span_s;
  } else {
    r.notes.push_back("fewer than 2 poses with an optimiser stamp: no sustained rate");
  }

  // Source rate: each frame's earliest replayer stamp.
  std::map<std::uint64_t, std::int64_t> published;
  auto note_published = [&](std::uint64_t k, std::int64_t t) {
    auto [it, fresh] = published.emplace(k, t);
    if (!fresh) it->second = std::min(it->second, t);
  };
  for (const auto& [k, p] : poses)
    if (p.source) note_published(k, *p.source);
  for (const auto& [k, cams] : frames)
    for (const auto& [c, row] : cams)
      if (row.published) note_published(k, *row.published);
  if (published.size() >= 2) {
    // frame_seq counts the source's frames, so frames that left no trace still count.
    const auto& [k0, t0] = *published.begin();
    const auto& [k1, t1] = *published.rbegin();
    r.publish_span_s = static_cast<double>(t1 - t0) * 1e-9;
    if (t1 > t0) r.publish_hz = static_cast<double>(k1 - k0) / r.publish_span_s;
  }

  // Latencies.
  std::vector<std::int64_t> e2e, tracker, depth, budget, optimiser, spread, between;
  std::map<int, std::vector<std::int64_t>> cam_tracker, cam_depth;
  bool any_depth = false;
  r.warmup = options.warmup;
  for (const auto& [k, cams] : frames)
    for (const auto& [c, row] : cams) {
      if (k < options.warmup) continue;
      if (row.published && row.tracked) cam_tracker[c].push_back(*row.tracked - *row.published);
      if (row.tracked && row.depth) cam_depth[c].push_back(*row.depth - *row.tracked);
      if (row.depth) any_depth = true;
    }
  for (const auto& [k, p] : poses) {
    FrameRow fr;
    fr.frame_seq = k;
    std::optional<std::int64_t> tracked, dep, first_pub, last_pub;
    if (auto it = frames.find(k); it != frames.end()) {
      for (const auto& [c, row] : it->second) {
        if (row.tracked && (!tracked || *row.tracked > *tracked)) fr.slowest_camera = c;
        if (row.tracked) tracked = std::max(tracked.value_or(*row.tracked), *row.tracked);
        if (row.depth) dep = std::max(dep.value_or(*row.depth), *row.depth);
        if (row.published) {
          first_pub = std::min(first_pub.value_or(*row.published), *row.published);
          last_pub = std::max(last_pub.value_or(*row.published), *row.published);
          fr.camera_published_after_ns[c] = *row.published;  // made relative to first_pub below
          if (row.tracked) fr.camera_tracker_ns[c] = *row.tracked - *row.published;
        }
      }
      for (auto& [c, t] : fr.camera_published_after_ns) t -= *first_pub;
    }
    if (p.source && p.pose) fr.end_to_end_ns = *p.pose - *p.source;
    if (first_pub && last_pub) fr.spread_ns = *last_pub - *first_pub;
    if (p.source && tracked) fr.tracker_ns = *tracked - *p.source;
    if (any_depth && tracked && dep) fr.depth_ns = *dep - *tracked;
    const std::optional<std::int64_t> before_budget = any_depth ? dep : tracked;
    if (before_budget && p.budget) fr.budget_ns = *p.budget - *before_budget;
    if (p.budget && p.pose) fr.optimiser_ns = *p.pose - *p.budget;
    r.frames.push_back(fr);
    if (k < options.warmup) continue;
    if (fr.end_to_end_ns) e2e.push_back(*fr.end_to_end_ns);
    if (fr.spread_ns) spread.push_back(*fr.spread_ns);
    if (fr.tracker_ns) tracker.push_back(*fr.tracker_ns);
    if (fr.depth_ns) depth.push_back(*fr.depth_ns);
    if (fr.budget_ns) budget.push_back(*fr.budget_ns);
    if (fr.optimiser_ns) optimiser.push_back(*fr.optimiser_ns);
    if (auto next = poses.find(k + 1); next != poses.end() && p.pose && next->second.source)
      between.push_back(*next->second.source - *p.pose);
  }
  r.end_to_end = stats_of(e2e);
  r.stages.emplace_back("tracker", stats_of(tracker));
  if (any_depth) r.stages.emplace_back("depth", stats_of(depth));
  r.stages.emplace_back("budget", stats_of(budget));
  r.stages.emplace_back("optimiser", stats_of(optimiser));
  r.publish_spread = stats_of(spread);
  r.between_frames = stats_of(between);
  std::set<int> cams;
  for (const auto& [c, n] : feature_count) cams.insert(c);
  for (const auto& [c, n] : depth_count) cams.insert(c);
  for (int c : cams) {
    CameraStats cs;
    cs.camera = c;
    cs.feature_sets = feature_count.count(c) ? feature_count.at(c) : 0;
    cs.depth_sets = depth_count.count(c) ? depth_count.at(c) : 0;
    cs.tracker = stats_of(cam_tracker[c]);
    cs.depth = stats_of(cam_depth[c]);
    r.cameras.push_back(cs);
  }
  if (feature_count.empty())
    r.notes.push_back("no FeatureSets recorded: no per-stage split (tracker, depth, budget) and no per-camera figures");
  if (e2e.empty()) r.notes.push_back("no RigPose carries both a replayer and an optimiser stage: no end-to-end latency");
  for (const auto& w : warnings) r.notes.push_back("reader: " + w);
  return r;
}

namespace {

double ms(std::int64_t ns) { return static_cast<double>(ns) * 1e-6; }

nlohmann::json json_of(const Stats& s) {
  return {{"n", s.n},           {"p50_ns", s.p50_ns},      {"p90_ns", s.p90_ns},      {"p99_ns", s.p99_ns},
          {"max_ns", s.max_ns}, {"min_ns", s.min_ns},      {"mean_ns", s.mean_ns},    {"p50_ms", ms(s.p50_ns)},
          {"p90_ms", ms(s.p90_ns)}, {"p99_ms", ms(s.p99_ns)}, {"max_ms", ms(s.max_ns)}, {"mean_ms", ms(s.mean_ns)}};
}

std::string row(const std::string& name, const Stats& s) {
  char buf[256];
  if (s.n == 0) {
    std::snprintf(buf, sizeof buf, "  %-26s %5s %10s %10s %10s %10s %10s\n", name.c_str(), "0", "-", "-", "-", "-", "-");
  } else {
    std::snprintf(buf, sizeof buf, "  %-26s %5zu %10.3f %10.3f %10.3f %10.3f %10.3f\n", name.c_str(), s.n,
                  ms(s.p50_ns), ms(s.p90_ns), ms(s.p99_ns), ms(s.max_ns), ms(s.mean_ns));
  }
  return buf;
}

}  // namespace

std::string to_table(const Report& r) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "recording: %s\n", r.recording.c_str());
  out += buf;
  std::snprintf(buf, sizeof buf, "poses delivered: %zu of %llu frames published (from %s)", r.poses,
                static_cast<unsigned long long>(r.frames_published), r.frames_published_from.c_str());
  out += buf;
  if (r.duplicate_poses) out += ", " + std::to_string(r.duplicate_poses) + " duplicate";
  out += "\n  by state:";
  for (const auto& [s, n] : r.poses_by_state) out += " " + s + " " + std::to_string(n);
  out += "\n";
  if (!r.missing_frames.empty()) {
    out += "  missing frame_seq:";
    for (std::size_t i = 0; i < r.missing_frames.size() && i < 20; ++i) out += " " + std::to_string(r.missing_frames[i]);
    if (r.missing_frames.size() > 20) out += " ... (" + std::to_string(r.missing_frames.size()) + ")";
    out += "\n";
  }
  std::snprintf(buf, sizeof buf, "sustained rate: %.3f frames/s (%zu poses over %.3f s, optimiser stamps)\n",
                r.sustained_hz, r.poses, r.pose_span_s);
  out += buf;
  if (r.warmup) out += "latency figures leave out frame_seq < " + std::to_string(r.warmup) + " (warm-up)\n";
  std::snprintf(buf, sizeof buf, "latency [ms]                 %5s %10s %10s %10s %10s %10s\n", "n", "p50", "p90", "p99",
                "max", "mean");
  out += buf;
  out += row("end to end (publish->pose)", r.end_to_end);
  for (const auto& [name, s] : r.stages) out += row("stage " + name, s);
  out += row("publish spread (cameras)", r.publish_spread);
  out += row("between frames", r.between_frames);
  for (const auto& c : r.cameras) {
    out += row("camera " + std::to_string(c.camera) + " tracker", c.tracker);
    if (c.depth_sets) out += row("camera " + std::to_string(c.camera) + " depth", c.depth);
  }
  for (const auto& n : r.notes) out += "note: " + n + "\n";
  return out;
}

std::string frames_table(const Report& r) {
  std::string out = "frame_seq   end-to-end    tracker      depth     budget  optimiser     spread  slowest camera [ms]\n";
  auto cell = [](const std::optional<std::int64_t>& v) {
    char b[32];
    if (v)
      std::snprintf(b, sizeof b, " %10.1f", ms(*v));
    else
      std::snprintf(b, sizeof b, " %10s", "-");
    return std::string(b);
  };
  for (const auto& f : r.frames) {
    char b[32];
    std::snprintf(b, sizeof b, "%9llu  ", static_cast<unsigned long long>(f.frame_seq));
    out += b + cell(f.end_to_end_ns) + cell(f.tracker_ns) + cell(f.depth_ns) + cell(f.budget_ns) + cell(f.optimiser_ns) +
           cell(f.spread_ns) + "  " + (f.slowest_camera >= 0 ? std::to_string(f.slowest_camera) : std::string("-")) +
           "\n";
  }
  return out;
}

nlohmann::json to_json(const Report& r) {
  nlohmann::json j;
  j["recording"] = r.recording;
  j["frames_published"] = r.frames_published;
  j["frames_published_from"] = r.frames_published_from;
  j["poses_delivered"] = r.poses;
  j["duplicate_poses"] = r.duplicate_poses;
  j["poses_by_state"] = r.poses_by_state;
  j["missing_frames"] = r.missing_frames;
  j["sustained_hz"] = r.sustained_hz;
  j["pose_span_s"] = r.pose_span_s;
  j["warmup_frames"] = r.warmup;
  j["publish_hz"] = r.publish_hz;
  j["publish_span_s"] = r.publish_span_s;
  j["end_to_end"] = json_of(r.end_to_end);
  j["stages"] = nlohmann::json::object();
  for (const auto& [name, s] : r.stages) j["stages"][name] = json_of(s);
  j["publish_spread"] = json_of(r.publish_spread);
  j["between_frames"] = json_of(r.between_frames);
  j["cameras"] = nlohmann::json::array();
  for (const auto& c : r.cameras)
    j["cameras"].push_back({{"camera", c.camera},
                            {"feature_sets", c.feature_sets},
                            {"depth_sets", c.depth_sets},
                            {"tracker", json_of(c.tracker)},
                            {"depth", json_of(c.depth)}});
  j["frames"] = nlohmann::json::array();
  auto opt = [](const std::optional<std::int64_t>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  auto cams_json = [](const std::map<int, std::int64_t>& m) {  // {"0": ns, ...}
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [c, v] : m) o[std::to_string(c)] = v;
    return o;
  };
  for (const auto& f : r.frames)
    j["frames"].push_back({{"frame_seq", f.frame_seq},
                           {"end_to_end_ns", opt(f.end_to_end_ns)},
                           {"tracker_ns", opt(f.tracker_ns)},
                           {"depth_ns", opt(f.depth_ns)},
                           {"budget_ns", opt(f.budget_ns)},
                           {"optimiser_ns", opt(f.optimiser_ns)},
                           {"spread_ns", opt(f.spread_ns)},
                           {"slowest_camera", f.slowest_camera},
                           {"camera_tracker_ns", cams_json(f.camera_tracker_ns)},
                           {"camera_published_after_ns", cams_json(f.camera_published_after_ns)}});
  j["notes"] = r.notes;
  return j;
}

}  // namespace omnislam::trace_stats
