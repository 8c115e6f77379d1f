#include "services/pipeline/inprocess.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/core/log.hpp"
#include "common/dataset/convert.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "fusion/budget/budget_config.hpp"
#include "fusion/depth/depth_config.hpp"
#include "fusion/estimation/odometry_config.hpp"
#include "services/sensor_replayer/image_wire.hpp"
#include "services/tracker/tracker_node.hpp"

namespace omnislam::pipeline {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

InProcessPipeline::InProcessPipeline(PipelineOptions options, NodeSink sink)
    : options_(std::move(options)), sink_(std::move(sink)) {}

Result<std::unique_ptr<InProcessPipeline>> InProcessPipeline::create(PipelineOptions options, NodeSink sink) {
  if (auto s = options.tracker.validate(); !s) return s.error();
  if (auto s = options.depth.depth.validate(); !s) return s.error();
  if (auto s = options.budget.budget.validate(); !s) return s.error();
  if (auto s = options.optimiser.odometry.validate(); !s) return s.error();
  if (options.image_encoding != "raw" && options.image_encoding != "png")
    return fail("pipeline: image_encoding must be raw or png, not '" + options.image_encoding + "'");
  // The budget manager waits for DepthSets only when a depth stage runs.
  options.budget.expect_depth = options.use_lidar;
  // Its virtual clock (one frame = 1 s, inputs all at once) gives the
  // adaptive wait nothing to measure: the fixed wait, as a lockstep run's
  // (deploy/launch/pipeline.yaml: 5 s, never reached) behaves.
  options.budget.adaptive_wait = false;
  return std::unique_ptr<InProcessPipeline>(new InProcessPipeline(std::move(options), std::move(sink)));
}

Status InProcessPipeline::set_rig(const Rig& rig_in) {
  // The services work from the calibration as it comes over the wire.
  const msg::RigCalibration m = msg::to_msg(rig_in, "inprocess", 0);
  auto rig = msg::from_msg(m, "in-process calibration");
  if (!rig) return rig.error();
  rig_ = *rig;
  trackers_.clear();
  for (int i = 0; i < static_cast<int>(rig_->cameras.size()); ++i) {
    tracker_service::TrackerNode::Options o{.camera = i, .tracker = options_.tracker, .stage = ""};
    auto node = std::make_unique<tracker_service::TrackerNode>(std::move(o), sink_);
    if (auto s = node->set_rig(*rig_); !s) return s;
    trackers_.push_back(std::move(node));
  }
  depth_.reset();
  if (options_.use_lidar && rig_->lidar) {
    depth_ = std::make_unique<depth::DepthNode>(options_.depth, sink_);
    if (auto s = depth_->set_rig(*rig_); !s) return s;
  }
  budget_ = std::make_unique<budget::BudgetNode>(options_.budget, sink_);
  if (auto s = budget_->set_rig(*rig_); !s) return s;
  optimiser_ = std::make_unique<optimiser::OptimiserNode>(options_.optimiser, sink_);
  if (auto s = optimiser_->set_rig(*rig_); !s) return s;
  quota_.reset();
  return {};
}

Result<std::optional<FrameResult>> InProcessPipeline::process_frame(const std::vector<msg::Image>& images,
                                                                    const std::vector<msg::PointCloud>& scans) {
  if (!rig_) return fail("pipeline: a frame before any calibration");
  FrameResult r;
  if (!images.empty()) {
    r.frame_seq = images.front().trace().frame_seq();
    r.stamp_ns = images.front().trace().exposure_ns();
  }
  // A virtual steady clock: one frame = 1 s, far beyond every wait, so a
  // wait that runs out over DDS runs out here too.
  const TimeNs now = static_cast<TimeNs>(r.frame_seq) * 1'000'000'000LL;
  const TimeNs later = now + 500'000'000LL;

  // Trackers (the quota of the previous frame applies).
  std::vector<msg::FeatureSet> feature_sets;
  auto t0 = std::chrono::steady_clock::now();
  for (const msg::Image& im : images) {
    const std::uint32_t cam = im.camera_index();
    if (cam >= trackers_.size()) {
      sink_.warn(fmt::format("pipeline: image for camera {} which is not in the rig; skipped", cam));
      continue;
    }
    if (auto fs = trackers_[cam]->on_image(im)) {
      r.features += fs->features().size();
      if (options_.taps.features) options_.taps.features(*fs);
      feature_sets.push_back(std::move(*fs));
    }
  }
  r.tracker_ms = ms_since(t0);

  // Depth: the frame's scans reach the depth stage before its features do.
  std::vector<msg::DepthSet> depth_sets;
  if (depth_) {
    t0 = std::chrono::steady_clock::now();
    for (const msg::PointCloud& s : scans) depth_->on_scan(s);
    for (const msg::FeatureSet& fs : feature_sets)
      for (auto& d : depth_->on_features(fs, now)) depth_sets.push_back(std::move(d));
    for (auto& d : depth_->poll(later)) depth_sets.push_back(std::move(d));
    r.depth_ms = ms_since(t0);
    for (const auto& d : depth_sets) {
      for (const auto& fd : d.depths()) r.with_depth += fd.status() == msg::DEPTH_OK;
      if (options_.taps.depth) options_.taps.depth(d);
    }
  }

  // Budget.
  t0 = std::chrono::steady_clock::now();
  std::vector<budget::BudgetOutput> outs;
  for (const auto& fs : feature_sets)
    for (auto& o : budget_->on_features(fs, now)) outs.push_back(std::move(o));
  for (const auto& d : depth_sets)
    for (auto& o : budget_->on_depth(d, now)) outs.push_back(std::move(o));
  for (auto& o : budget_->poll(later)) outs.push_back(std::move(o));
  r.budget_ms = ms_since(t0);

  std::optional<FrameResult> result;
  for (auto& o : outs) {
    if (options_.taps.quota) options_.taps.quota(o.quota);
    if (options_.taps.selected) options_.taps.selected(o.selected);
    for (auto& t : trackers_) t->on_quota(o.quota);
    t0 = std::chrono::steady_clock::now();
    auto out = optimiser_->on_selected(o.selected);
    r.optimiser_ms += ms_since(t0);
    if (!out) continue;
    if (options_.taps.feedback) options_.taps.feedback(out->feedback);
    budget_->on_feedback(out->feedback);
    if (depth_) depth_->on_pose(out->pose);
    FrameResult fr = r;
    fr.selected = o.selected.observations().size();
    fr.frame_seq = out->pose.trace().frame_seq();
    fr.stamp_ns = out->pose.trace().exposure_ns();
    fr.pose = std::move(out->pose);
    result = std::move(fr);
  }
  return result;
}

Result<RunResult> run_dataset(const std::string& input, const PipelineOptions& options, const RunOptions& run) {
  dataset::DatasetOptions dopt;
  // Called from the read-ahead thread (the reader's warnings) and from here:
  // one at a time, so a caller's callback needs no lock of its own.
  auto warning_mutex = std::make_shared<std::mutex>();
  dopt.on_warning = [warning_mutex, f = run.on_warning](const std::string& w) {
    std::lock_guard<std::mutex> lock(*warning_mutex);
    if (f) f(w);
    else log().warn("{}", w);
  };
  auto reader = dataset::open_dataset(input, dopt);
  if (!reader) return reader.error();
  auto dropout_counts = std::make_shared<dataset::DropoutCounts>();
  if (!run.dropouts.empty()) {
    reader = dataset::with_dropouts(std::move(*reader), run.dropouts, dopt, dropout_counts);
    if (!reader) return reader.error();
  }
  // Images decoded ahead in worker threads (the same bytes as decoding here).
  auto prefetch = dataset::PrefetchReader::create(std::move(*reader), replay::wire_prefetch_options(options.image_encoding));
  if (!prefetch) return prefetch.error();
  auto& in = **prefetch;
  RunResult result;
  NodeSink sink;
  sink.warn = [](const std::string& m) { log().warn("{}", m); };
  sink.info = [](const std::string& m) { log().info("{}", m); };
  auto pipe = InProcessPipeline::create(options, sink);
  if (!pipe) return pipe.error();

  std::vector<std::string> camera_names;
  std::map<int, std::uint64_t> image_seq;
  std::uint64_t scan_seq = 0, frame = 0;
  bool frame_open = false, any_frame = false;
  TimeNs frame_stamp = 0;
  std::optional<TimeNs> t0;
  std::vector<msg::Image> images;
  std::vector<msg::PointCloud> scans;
  bool done = false;

  auto close_frame = [&]() -> Status {
    if (!frame_open) return {};
    frame_open = false;
    auto r = (*pipe)->process_frame(images, scans);
    images.clear();
    scans.clear();
    if (!r) return r.error();
    if (!*r) {
      ++result.frames_without_pose;
      return {};
    }
    if (run.on_frame) run.on_frame(**r);
    result.frames.push_back(std::move(**r));
    if (run.max_frames > 0 && result.frames.size() + result.frames_without_pose >= run.max_frames) done = true;
    return {};
  };

  while (!done) {
    auto pe = in.next();
    if (!pe) return pe.error();
    if (!*pe) break;
    dataset::Event* e = &(*pe)->event;
    if (auto* c = std::get_if<dataset::CalibrationEvent>(e)) {
      if (auto s = close_frame(); !s) return s.error();
      if (auto s = (*pipe)->set_rig(c->rig); !s) return s.error();
      result.rig = *(*pipe)->rig();
      camera_names.clear();
      for (const auto& cam : c->rig.cameras) camera_names.push_back(cam.name);
      continue;
    }
    const TimeNs stamp = dataset::event_stamp(*e);
    if (!t0) t0 = stamp;
    if (!result.first_stamp_ns) result.first_stamp_ns = stamp;
    result.last_stamp_ns = std::max(result.last_stamp_ns, stamp);
    if (stamp < *t0 + s_to_ns(run.start_s)) continue;
    if (run.end_s > 0 && stamp > *t0 + s_to_ns(run.end_s)) break;
    if (auto* im = std::get_if<dataset::ImageEvent>(e)) {
      if (!frame_open || stamp != frame_stamp) {
        if (auto s = close_frame(); !s) return s.error();
        if (done) break;
        if (any_frame) ++frame;
        any_frame = true;
        frame_stamp = stamp;
        frame_open = true;
      }
      if (const Status& s = (*pe)->prepared; !s) {
        ++result.bad_images;
        dopt.on_warning(im->source + ": " + s.message());
        continue;
      }
      const std::string name =
          im->camera_index < static_cast<int>(camera_names.size()) ? camera_names[im->camera_index] : "";
      msg::Image m = dataset::to_msg(*im, frame, image_seq[im->camera_index]++, name);
      msg::add_stage(m.trace(), "replayer");
      images.push_back(std::move(m));
    } else if (auto* sc = std::get_if<dataset::ScanEvent>(e)) {
      if (!options.use_lidar) continue;
      msg::PointCloud m = dataset::to_msg(*sc, frame, scan_seq++);
      msg::add_stage(m.trace(), "replayer");
      scans.push_back(std::move(m));
    }
  }
  if (auto s = close_frame(); !s) return s.error();
  prefetch->reset();  // the reader thread is done with the counts
  result.dropouts = *dropout_counts;
  if (const estimation::PanoramicOdometry* odo = (*pipe)->optimiser().odometry();
      odo && odo->extrinsics_refiner().enabled())
    result.extrinsics_refinement = odo->extrinsics_refiner().summary();
  return result;
}

Result<PipelineOptions> read_pipeline_options(const std::string& yaml_path) {
  PipelineOptions o;
  // Said plainly (yaml-cpp's own words were "bad file: <path>").
  if (std::ifstream probe(yaml_path); !probe) {
    return fail(yaml_path + ": cannot open the pipeline config file: " +
                (std::filesystem::exists(yaml_path) ? "not readable" : "no such file"));
  }
  try {
    const YAML::Node root = YAML::LoadFile(yaml_path);
    if (root["tracker"]) {
      auto t = tracking::TrackerConfig::from_yaml_file(yaml_path);
      if (!t) return t.error();
      o.tracker = *t;
    }
    if (root["depth"]) {
      auto d = depth::read_depth_config(yaml_path);
      if (!d) return d.error();
      o.depth.depth = *d;
    }
    if (root["budget"]) {
      auto b = budget::BudgetConfig::from_yaml_file(yaml_path);
      if (!b) return b.error();
      o.budget.budget = *b;
    }
    if (root["optimiser"]) {
      auto p = estimation::odometry_options_from_yaml_file(yaml_path);
      if (!p) return p.error();
      o.optimiser.odometry = *p;
    }
  } catch (const std::exception& e) {
    return fail(yaml_path + ": " + e.what());
  }
  return o;
}

}  // namespace omnislam::pipeline
