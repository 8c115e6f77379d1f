#include "services/budget_manager/budget_node.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "common/msg/trace.hpp"
#include "common/msg/validate.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::budget {
namespace {

bool valid_bearing(const std::array<float, 3>& b) {
  const double n = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
  return std::isfinite(n) && std::abs(n - 1.0) <= 1e-3;
}

}  // namespace

BudgetNode::BudgetNode(Options options, NodeSink sink) : options_(std::move(options)), sink_(std::move(sink)) {}

void BudgetNode::count(const std::string& name, std::uint64_t n) {
  counters_[name] += n;
  sink_.count(name, n);  // NodeSink::count adds
}

Status BudgetNode::set_rig(const Rig& rig) {
  std::vector<Eigen::Isometry3d> T;
  for (const auto& c : rig.cameras) T.push_back(c.T_rig_cam);
  if (manager_) {
    if (auto s = manager_->set_cameras(T); !s) {
      manager_.reset();
      pending_.clear();
      return s.error().context(topics::kRigCalibration);
    }
  } else {
    auto m = BudgetManager::create(options_.budget, T);
    if (!m) return m.error().context(topics::kRigCalibration);
    manager_.emplace(std::move(*m));
  }
  has_lidar_ = rig.lidar.has_value();
  const std::size_t n = rig.cameras.size();
  missing_in_a_row_.resize(n, {0, 0});
  silent_.resize(n, {false, false});
  for (auto& [stamp, p] : pending_) {
    p.features.resize(n);
    p.depths.resize(n);
    p.depth_done.resize(n, false);
  }
  return ok_status();
}

bool BudgetNode::complete(const Pending& p) const {
  for (std::size_t c = 0; c < p.features.size(); ++c) {
    const bool silent_features = c < silent_.size() && silent_[c][0];
    const bool silent_depth = c < silent_.size() && silent_[c][1];
    if (!p.features[c]) {
      if (silent_features) continue;  // not waited for (nor its depth)
      return false;
    }
    if (expects_depth() && !p.depth_done[c] && !silent_depth) return false;
  }
  return true;
}

void BudgetNode::hear_from(int c, int input) {
  if (c < 0 || c >= static_cast<int>(silent_.size())) return;
  missing_in_a_row_[c][input] = 0;
  if (!silent_[c][input]) return;
  silent_[c][input] = false;
  count("cameras_back");
  warn(fmt::format("camera {}: a {} again; frames wait for it again", c, input == 0 ? "FeatureSet" : "DepthSet"));
}

void BudgetNode::update_silence(const Pending& p) {
  if (options_.silent_after_frames <= 0) return;
  for (std::size_t c = 0; c < p.features.size() && c < silent_.size(); ++c) {
    const bool has[2] = {p.features[c].has_value(), !expects_depth() || !p.features[c] || p.depth_done[c]};
    for (int input = 0; input < 2; ++input) {
      if (has[input]) continue;  // (a camera heard from was reset by hear_from)
      if (++missing_in_a_row_[c][input] < options_.silent_after_frames || silent_[c][input]) continue;
      silent_[c][input] = true;
      count("cameras_silenced");
      warn(fmt::format("camera {}: no {} in the last {} frames: frames no longer wait for it (until it sends again)", c,
                       input == 0 ? "FeatureSet" : "DepthSet", missing_in_a_row_[c][input]));
    }
  }
}

BudgetNode::Pending& BudgetNode::frame(TimeNs exposure_ns, TimeNs steady_now_ns) {
  auto it = pending_.find(exposure_ns);
  if (it != pending_.end()) return it->second;
  Pending& p = pending_[exposure_ns];
  const std::size_t n = static_cast<std::size_t>(num_cameras());
  p.features.resize(n);
  p.depths.resize(n);
  p.depth_done.assign(n, false);
  p.first_ns = steady_now_ns;
  p.last_ns = steady_now_ns;
  count("frames_in");
  return p;
}

void BudgetNode::mark(Pending& p, TimeNs steady_now_ns) {
  p.last_ns = std::max(p.last_ns, steady_now_ns);
  if (!p.complete_ns && complete(p)) p.complete_ns = steady_now_ns;
}

void BudgetNode::record_assembly(TimeNs assembly_ns) {
  assembly_ns_.push_back(std::max<TimeNs>(0, assembly_ns));
  while (assembly_ns_.size() > kAssemblyWindow) assembly_ns_.pop_front();
}

std::int64_t BudgetNode::frame_wait_now_ns() const {
  const std::int64_t floor_ns = options_.frame_wait_ns;
  if (!options_.adaptive_wait) return floor_ns;
  const std::int64_t cap_ns = std::max(floor_ns, options_.max_frame_wait_ns);
  if (assembly_ns_.empty()) return cap_ns;
  const TimeNs longest = *std::max_element(assembly_ns_.begin(), assembly_ns_.end());
  const double want = options_.wait_margin * static_cast<double>(longest);
  return std::clamp(static_cast<std::int64_t>(want), floor_ns, cap_ns);
}

// A DepthSet must answer its FeatureSet: same size, same ids in the same order.
void BudgetNode::check_depth(Pending& p, int c) {
  if (!p.features[c] || !p.depths[c]) return;
  const auto& fs = *p.features[c];
  const auto& ds = *p.depths[c];
  std::string problem;
  if (ds.depths().size() != fs.features().size()) {
    problem = fmt::format("{} depths for a FeatureSet of {} features", ds.depths().size(), fs.features().size());
  } else {
    for (std::size_t i = 0; i < ds.depths().size(); ++i)
      if (ds.depths()[i].feature_id() != fs.features()[i].id()) {
        problem = fmt::format("depths[{}].feature_id {:#x} is not the FeatureSet's feature id {:#x}", i,
                              ds.depths()[i].feature_id(), fs.features()[i].id());
        break;
      }
  }
  if (problem.empty()) return;
  count("malformed_inputs");
  count("depth_mismatch");
  warn(fmt::format("{}: frame {} (exposure {} ns): {}; the camera goes on without depth", topics::camera_depth(c),
                   ds.trace().frame_seq(), ds.trace().exposure_ns(), problem));
  p.depths[c].reset();
}

bool BudgetNode::admit(std::uint32_t camera_index, TimeNs stamp, std::uint64_t frame_seq, const std::string& what,
                       TimeNs steady_now_ns) {
  if (camera_index >= static_cast<std::uint32_t>(num_cameras())) {
    count("malformed_inputs");
    count("unknown_camera");
    warn(fmt::format("{}: camera_index {} is not in the rig ({} cameras); dropped", what, camera_index, num_cameras()));
    return false;
  }
  if (last_emitted_ && stamp <= *last_emitted_) {
    // How long that frame would have needed: the adaptive wait learns from it.
    if (auto it = recent_first_ns_.find(stamp); it != recent_first_ns_.end())
      record_assembly(steady_now_ns - it->second);
    count("late_inputs");
    warn(fmt::format("{}: frame {} (exposure {} ns) is late: frame {} ns is already out; dropped", what, frame_seq,
                     stamp, *last_emitted_));
    return false;
  }
  return true;
}

std::vector<BudgetOutput> BudgetNode::on_features(const msg::FeatureSet& m, TimeNs steady_now_ns) {
  return on_features(msg::FeatureSet(m), steady_now_ns);
}

std::vector<BudgetOutput> BudgetNode::on_depth(const msg::DepthSet& m, TimeNs steady_now_ns) {
  return on_depth(msg::DepthSet(m), steady_now_ns);
}

std::vector<BudgetOutput> BudgetNode::on_features(msg::FeatureSet&& m, TimeNs steady_now_ns) {
  count("feature_sets_in");
  if (!ready()) {
    count("no_calibration");
    return {};
  }
  const int c = static_cast<int>(m.camera_index());
  const std::string what = topics::camera_features(c);
  const TimeNs stamp = m.trace().exposure_ns();
  hear_from(c, 0);  // also when late: the camera is alive
  if (!admit(m.camera_index(), stamp, m.trace().frame_seq(), what, steady_now_ns)) return poll(steady_now_ns);
  Pending& p = frame(stamp, steady_now_ns);
  if (p.features[c]) {
    count("duplicate_inputs");
    warn(fmt::format("{}: frame {} (exposure {} ns) came twice; the second is dropped", what, m.trace().frame_seq(), stamp));
    return poll(steady_now_ns);
  }
  std::size_t bad = 0;
  std::string first_bad;
  for (std::size_t i = 0; i < m.features().size(); ++i) {
    const auto& f = m.features()[i];
    if (valid_bearing(f.bearing_cam()) && std::isfinite(f.u()) && std::isfinite(f.v())) continue;
    if (bad++ == 0) first_bad = fmt::format("features[{}] (id {:#x})", i, f.id());
  }
  if (bad > 0) {
    count("malformed_inputs");
    count("bad_features", bad);
    warn(fmt::format("{}: frame {}: {} of {} features have a non-finite pixel or a bearing that is not a unit vector "
                     "(first: {}); those are dropped",
                     what, m.trace().frame_seq(), bad, m.features().size(), first_bad));
  }
  count("features_in", m.features().size());
  p.features[c] = std::move(m);
  check_depth(p, c);
  mark(p, steady_now_ns);
  return poll(steady_now_ns);
}

std::vector<BudgetOutput> BudgetNode::on_depth(msg::DepthSet&& m, TimeNs steady_now_ns) {
  count("depth_sets_in");
  if (!ready()) {
    count("no_calibration");
    return {};
  }
  const int c = static_cast<int>(m.camera_index());
  const std::string what = topics::camera_depth(c);
  const TimeNs stamp = m.trace().exposure_ns();
  hear_from(c, 1);
  if (!admit(m.camera_index(), stamp, m.trace().frame_seq(), what, steady_now_ns)) return poll(steady_now_ns);
  std::string problem;
  if (auto s = msg::validate(m, what); !s) {
    problem = s.message();
  } else {
    for (std::size_t i = 0; i < m.depths().size() && problem.empty(); ++i) {
      const auto& d = m.depths()[i];
      if (d.status() == msg::DEPTH_OK && !(d.range_m() > 0 && std::isfinite(d.range_m()) && d.sigma_m() > 0 && std::isfinite(d.sigma_m())))
        problem = fmt::format("{}: depths[{}]: DEPTH_OK needs finite range_m > 0 and sigma_m > 0", what, i);
    }
  }
  Pending& p = frame(stamp, steady_now_ns);
  if (p.depth_done[c]) {
    count("duplicate_inputs");
    warn(fmt::format("{}: frame {} (exposure {} ns) came twice; the second is dropped", what, m.trace().frame_seq(), stamp));
    return poll(steady_now_ns);
  }
  p.depth_done[c] = true;
  if (!problem.empty()) {
    count("malformed_inputs");
    count("bad_depth_sets");
    warn(problem + "; the camera goes on without depth");
  } else {
    p.depths[c] = std::move(m);
    check_depth(p, c);
  }
  mark(p, steady_now_ns);
  return poll(steady_now_ns);
}

void BudgetNode::on_feedback(const msg::TrackingFeedback& m) {
  count("feedback_in");
  if (!ready()) return;
  const TimeNs stamp = m.trace().exposure_ns();
  if (latest_feedback_ && stamp <= *latest_feedback_) {
    count("late_inputs");
    warn(fmt::format("{}: feedback for exposure {} ns after feedback for {} ns; dropped", topics::kTrackingFeedback,
                     stamp, *latest_feedback_));
    return;
  }
  Feedback f;
  f.inlier_ids.assign(m.inlier_ids().begin(), m.inlier_ids().end());
  f.outlier_ids.assign(m.outlier_ids().begin(), m.outlier_ids().end());
  for (const auto& r : m.cameras()) {
    if (r.camera_index() >= static_cast<std::uint32_t>(num_cameras())) {
      count("malformed_inputs");
      count("unknown_camera");
      warn(fmt::format("{}: cameras[].camera_index {} is not in the rig ({} cameras); that entry is ignored",
                       topics::kTrackingFeedback, r.camera_index(), num_cameras()));
      continue;
    }
    f.cameras.push_back({static_cast<int>(r.camera_index()), r.inliers(), r.outliers()});
  }
  manager_->add_feedback(f);
  latest_feedback_ = stamp;
}

std::vector<BudgetOutput> BudgetNode::poll(TimeNs steady_now_ns) {
  std::vector<BudgetOutput> out;
  if (!ready()) return out;
  while (!pending_.empty()) {
    auto it = pending_.begin();
    Pending& p = it->second;
    const bool overflow = static_cast<int>(pending_.size()) > options_.max_pending_frames;
    bool go = overflow;
    if (!go && p.complete_ns) {
      const bool need_feedback = options_.feedback_wait_ns > 0 && latest_feedback_ && last_emitted_ &&
                                 *latest_feedback_ < *last_emitted_;
      if (!need_feedback) {
        go = true;
      } else if (steady_now_ns - *p.complete_ns >= options_.feedback_wait_ns) {
        count("feedback_timeouts");
        warn(fmt::format("{}: no feedback for the frame at {} ns within {} ms; frame {} ns goes on without it",
                         topics::kTrackingFeedback, *last_emitted_, options_.feedback_wait_ns / 1'000'000, it->first));
        go = true;
      } else if (!p.counted_feedback_wait) {
        p.counted_feedback_wait = true;
        count("feedback_waits");
      }
    } else if (!go && steady_now_ns - p.first_ns >= frame_wait_now_ns()) {
      go = true;
    }
    if (!go) break;
    if (!complete(p)) report_incomplete(it->first, p);
    update_silence(p);
    record_assembly(p.last_ns - p.first_ns);
    recent_first_ns_[it->first] = p.first_ns;
    while (recent_first_ns_.size() > 8) recent_first_ns_.erase(recent_first_ns_.begin());
    out.push_back(emit(it->first, p));
    last_emitted_ = it->first;
    pending_.erase(it);
  }
  if (!out.empty() && options_.adaptive_wait)
    sink_.gauge("frame_wait_ms", static_cast<std::uint64_t>(frame_wait_now_ns() / 1'000'000));
  return out;
}

void BudgetNode::report_incomplete(TimeNs exposure_ns, const Pending& p) {
  count("frames_incomplete");
  missing_.resize(p.features.size(), 0);
  std::string cameras;
  bool say = false;
  for (std::size_t c = 0; c < p.features.size(); ++c) {
    const bool no_features = !p.features[c];
    const bool no_depth = expects_depth() && !p.depth_done[c];
    if (!no_features && !no_depth) continue;
    const std::uint64_t n = ++missing_[c];
    say = say || (n & (n - 1)) == 0;  // the 1st, 2nd, 4th, 8th ... time for this camera
    cameras += fmt::format("{}{} ({}, {} frames so far)", cameras.empty() ? "" : ", ", c,
                           no_features ? "no FeatureSet" : "no DepthSet", n);
  }
  if (say)
    warn(fmt::format("frame at {} ns emitted incomplete after waiting {} ms: camera {}", exposure_ns,
                     frame_wait_now_ns() / 1'000'000, cameras));
}

BudgetOutput BudgetNode::emit(TimeNs exposure_ns, const Pending& p) {
  const int N = num_cameras();
  // Scratch kept between frames (10 k candidates: no page faults per frame).
  std::vector<CameraCandidates>& frame = frame_;
  std::vector<std::vector<int>>& source = source_;  // candidate -> index in the FeatureSet
  frame.resize(N);
  source.resize(N);
  for (int c = 0; c < N; ++c) {
    frame[c].present = false;
    frame[c].num_live = 0;
    frame[c].candidates.clear();
    source[c].clear();
  }
  const msg::Trace* trace = nullptr;
  std::uint32_t cameras_in = 0;
  for (int c = 0; c < N; ++c) {
    if (!p.features[c]) continue;
    const auto& fs = *p.features[c];
    if (!trace) trace = &fs.trace();
    ++cameras_in;
    CameraCandidates& cc = frame[c];
    cc.present = true;
    cc.num_live = fs.num_candidates();
    const msg::DepthSet* ds = p.depths[c] ? &*p.depths[c] : nullptr;
    cc.candidates.reserve(fs.features().size());
    source[c].reserve(fs.features().size());
    for (std::size_t i = 0; i < fs.features().size(); ++i) {
      const auto& f = fs.features()[i];
      if (!valid_bearing(f.bearing_cam()) || !std::isfinite(f.u()) || !std::isfinite(f.v())) continue;
      Candidate k;
      k.id = f.id();
      k.bearing_cam = Eigen::Vector3f(f.bearing_cam()[0], f.bearing_cam()[1], f.bearing_cam()[2]).normalized();
      k.age = f.age();
      k.score = f.score();
      if (ds && ds->depths()[i].status() == msg::DEPTH_OK) {
        k.depth_ok = true;
        k.range_m = ds->depths()[i].range_m();
      }
      cc.candidates.push_back(k);
      source[c].push_back(static_cast<int>(i));
    }
  }
  if (!trace)
    for (int c = 0; c < N && !trace; ++c)
      if (p.depths[c]) trace = &p.depths[c]->trace();

  const Selection sel = manager_->select(frame);

  BudgetOutput o;
  msg::Trace t;
  if (trace) t = *trace;
  else t.exposure_ns(exposure_ns);
  msg::add_stage(t, options_.stage, now_ns());
  o.selected.trace(t);
  o.selected.num_cameras_in_frame(cameras_in);
  o.selected.observations().reserve(sel.picks.size());
  for (const Pick& k : sel.picks) {
    const int i = source[k.camera][k.index];
    const auto& f = p.features[k.camera]->features()[i];
    msg::Observation ob;
    ob.camera_index(static_cast<std::uint32_t>(k.camera));
    ob.feature_id(f.id());
    ob.u(f.u());
    ob.v(f.v());
    ob.bearing_cam(f.bearing_cam());
    ob.age(f.age());
    ob.score(f.score());
    ob.descriptor(f.descriptor());
    if (p.depths[k.camera]) {
      const auto& d = p.depths[k.camera]->depths()[i];
      ob.depth_status(d.status());
      ob.range_m(d.status() == msg::DEPTH_OK ? d.range_m() : 0.0f);
      ob.range_sigma_m(d.status() == msg::DEPTH_OK ? d.sigma_m() : 0.0f);
    } else {
      // No DepthSet: STALE_SCAN when one was expected, NO_RETURN for a rig without LiDAR.
      ob.depth_status(expects_depth() ? msg::DEPTH_STALE_SCAN : msg::DEPTH_NO_RETURN);
      ob.range_m(0);
      ob.range_sigma_m(0);
    }
    o.selected.observations().push_back(std::move(ob));
  }
  o.quota.trace(t);
  o.quota.total_budget(sel.total_budget);
  for (int c = 0; c < N; ++c) {
    msg::CameraQuota q;
    q.camera_index(static_cast<std::uint32_t>(c));
    q.quota(sel.cameras[c].quota);
    q.weight(sel.cameras[c].weight);
    q.selected(sel.cameras[c].selected);
    o.quota.quotas().push_back(q);
  }
  count("frames_out");
  count("features_selected", sel.picks.size());
  count("duplicates_removed", sel.duplicates_removed);
  sink_.gauge("last_selected", sel.picks.size());
  sink_.gauge("last_duplicates", sel.duplicates_removed);
  sink_.gauge("last_cameras_in_frame", cameras_in);
  return o;
}

}  // namespace omnislam::budget
