// omnislam-inprocess: the whole pipeline in one process, without DDS
// (services/pipeline): every service's node chained as a lockstep replay
// over DDS would deliver the messages. It is the reference the services must
// reproduce exactly, and the quick way to evaluate the estimator on a
// dataset folder or MCAP file (docs/inprocess.md).
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <numeric>
#include <sstream>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "common/core/memory.hpp"
#include "common/core/cli.hpp"
#include "common/core/log.hpp"
#include "common/eval/evaluate.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/enum_names.hpp"
#include "common/msg/rig_calibration.hpp"
#include "services/pipeline/inprocess.hpp"

using namespace omnislam;

namespace {

std::string tum_line(TimeNs stamp_ns, const Eigen::Isometry3d& T_world_rig) {
  const Eigen::Quaterniond q(T_world_rig.rotation());
  const Eigen::Vector3d t = T_world_rig.translation();
  return fmt::format("{:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f} {:.9f}", static_cast<double>(stamp_ns) * 1e-9,
                     t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w());
}

// FNV-1a over the message's CDR bytes with the trace's stage stamps (wall
// clock) left out: equal digests = equal content.
template <class M>
std::uint64_t content_digest(M m) {
  m.trace().stages().clear();
  auto bytes = msg::encode(m);
  std::uint64_t h = 1469598103934665603ULL;
  if (!bytes) return 0;
  for (std::uint8_t b : *bytes) h = (h ^ b) * 1099511628211ULL;
  return h;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  memory::keep_freed_memory();  // before the first image-sized allocation (common/core/memory.hpp)
  std::string input, config_path, out_path, stats_path, gt_path, digests_path, log_level = "warn";
  long budget = -1;
  bool no_lidar = false, single_centre = false;
  double start_s = 0, end_s = 0, progress_s = 1.0;
  std::size_t max_frames = 0;
  std::vector<std::string> dropout_texts;
  CLI::App app{"omnislam-inprocess: the whole pipeline in one process (no DDS) on a dataset folder or MCAP"};
  app.add_option("INPUT", input, "dataset folder (EuRoC/ASL, KITTI raw) or MCAP file")->required();
  app.add_option("--config", config_path, "YAML with tracker:, depth:, budget:, optimiser: sections (all optional)");
  app.add_option("--budget", budget, "total feature budget B per frame (overrides budget.total_budget); 0 = all features")
      ->check(cli::range(0, 1e6));
  app.add_flag("--no-lidar", no_lidar, "ignore the LiDAR: no depth stage, the map is up to scale");
  app.add_flag("--single-centre", single_centre,
               "the seed's single panoramic centre instead of one ray origin per camera (comparison)");
  app.add_option("--start", start_s, "skip data before first stamp + START [s]")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_option("--end", end_s, "stop after first stamp + END [s]; 0 = to the end")
      ->check(cli::at_least(0))->capture_default_str();
  app.add_option("--max-frames", max_frames, "stop after this many frames; 0 = all");
  app.add_option("--dropout", dropout_texts, dataset::kDropoutOptionHelp);
  app.add_option("--out", out_path, "write the poses as a TUM trajectory (t x y z qx qy qz qw)");
  app.add_option("--stats", stats_path, "write per-frame numbers as CSV (state, features, selected, stage ms)");
  app.add_option("--stage-digests", digests_path,
                 "write one line per message between the stages (frame_seq, stage, camera, a 64-bit digest of its "
                 "content without the trace's wall-clock stamps): diff two runs' files to find where they part");
  app.add_option("--ground-truth", gt_path,
                 "reference trajectory (TUM/EuRoC, e.g. the simulator's groundtruth_tum.txt): prints ATE "
                 "(SE(3) alignment when metric, Sim(3) when up to scale) and the error on the progress line");
  app.add_option("--progress", progress_s, "progress line on stderr every ... [s]; 0 = none")
      ->check(cli::at_least(0))->capture_default_str();
  cli::add_log_level(app, log_level);
  if (auto rc = cli::parse(app, argc, argv)) return *rc;
  if (end_s > 0 && end_s <= start_s) {
    std::fprintf(stderr, "error: --end %g s must be after --start %g s (or 0 = to the end)\n", end_s, start_s);
    return 2;
  }
  init_logging("inprocess", log_level);
  auto parsed_dropouts = dataset::parse_dropouts(dropout_texts);
  if (!parsed_dropouts) {
    std::fprintf(stderr, "error: --%s\n", parsed_dropouts.message().c_str());
    return 2;
  }
  const std::vector<dataset::DropoutSpec> dropouts = std::move(*parsed_dropouts);

  pipeline::PipelineOptions options;
  if (!config_path.empty()) {
    auto o = pipeline::read_pipeline_options(config_path);
    if (!o) { std::fprintf(stderr, "error: %s\n", o.message().c_str()); return 2; }
    options = *o;
  }
  if (budget >= 0) options.budget.budget.total_budget = static_cast<std::uint32_t>(budget);
  options.use_lidar = !no_lidar;
  if (single_centre) options.optimiser.odometry.pose.centre_model = estimation::CentreModel::single_centre;

  std::optional<eval::Trajectory> gt;
  if (!gt_path.empty()) {
    auto f = eval::detect_format(gt_path);
    if (!f) { std::fprintf(stderr, "error: %s\n", f.message().c_str()); return 2; }
    auto t = eval::read_trajectory(gt_path, *f);
    if (!t) { std::fprintf(stderr, "error: %s\n", t.message().c_str()); return 2; }
    gt = std::move(*t);
  }
  std::ofstream out;
  if (!out_path.empty()) {
    out.open(out_path);
    if (!out) { std::fprintf(stderr, "error: %s: cannot write\n", out_path.c_str()); return 2; }
  }
  std::ofstream digests;
  if (!digests_path.empty()) {
    digests.open(digests_path);
    if (!digests) { std::fprintf(stderr, "error: %s: cannot write\n", digests_path.c_str()); return 2; }
    digests << "frame_seq stage camera digest\n";
    auto line = [&digests](std::uint64_t seq, const char* stage, long camera, std::uint64_t d) {
      digests << seq << ' ' << stage << ' ' << camera << ' ' << fmt::format("{:016x}", d) << '\n';
    };
    options.taps.features = [line](const msg::FeatureSet& m) {
      line(m.trace().frame_seq(), "features", m.camera_index(), content_digest(m));
    };
    options.taps.depth = [line](const msg::DepthSet& m) {
      line(m.trace().frame_seq(), "depth", m.camera_index(), content_digest(m));
    };
    options.taps.quota = [line](const msg::BudgetQuota& m) { line(m.trace().frame_seq(), "quota", -1, content_digest(m)); };
    options.taps.selected = [line](const msg::SelectedFeatures& m) {
      line(m.trace().frame_seq(), "selected", -1, content_digest(m));
    };
    options.taps.feedback = [line](const msg::TrackingFeedback& m) {
      line(m.trace().frame_seq(), "feedback", -1, content_digest(m));
    };
  }
  std::ofstream stats;
  if (!stats_path.empty()) {
    stats.open(stats_path);
    if (!stats) { std::fprintf(stderr, "error: %s: cannot write\n", stats_path.c_str()); return 2; }
    stats << "frame_seq,stamp_ns,state,features,with_depth,selected,num_inliers,tracker_ms,depth_ms,budget_ms,optimiser_ms\n";
  }

  // The ground-truth pose nearest in time (progress only; the final ATE
  // associates properly).
  auto gt_at = [&](TimeNs t) -> std::optional<Eigen::Isometry3d> {
    if (!gt || gt->poses.empty()) return std::nullopt;
    auto it = std::lower_bound(gt->poses.begin(), gt->poses.end(), t,
                               [](const eval::StampedPose& p, TimeNs s) { return p.stamp < s; });
    if (it == gt->poses.end()) --it;
    if (std::llabs(it->stamp - t) > 5'000'000) return std::nullopt;
    return it->T_world_body;
  };
  std::optional<Eigen::Isometry3d> T_gt_world;  // maps the estimate's world (rig at frame 0) into the reference
  const TimeNs wall0 = steady_now_ns();
  TimeNs last_progress = wall0;
  std::size_t n = 0;
  eval::Trajectory est;
  est.source = "omnislam-inprocess";
  est.has_stamps = true;
  bool metric = true;
  // Only a pose the estimator tracked is a result: INITIALISING frames carry
  // the identity (measured: a run that never initialised reported "20 with a
  // pose (0 lost)" and an ATE of the identity trajectory).
  auto from_tracking = [](const msg::RigPose& p) { return p.state() != msg::TRACKING_INITIALISING; };

  pipeline::RunOptions run;
  run.start_s = start_s;
  run.end_s = end_s;
  run.max_frames = max_frames;
  run.dropouts = dropouts;
  run.on_frame = [&](const pipeline::FrameResult& r) {
    ++n;
    auto T = msg::from_msg(r.pose.T_world_rig(), "RigPose");
    if (T && from_tracking(r.pose)) est.poses.push_back({r.stamp_ns, *T});
    if (r.pose.state() == msg::TRACKING_UP_TO_SCALE) metric = false;
    if (out && T) out << tum_line(r.stamp_ns, *T) << '\n';
    if (stats)
      stats << r.frame_seq << ',' << r.stamp_ns << ',' << msg::name(r.pose.state()) << ',' << r.features << ','
            << r.with_depth << ',' << r.selected << ',' << r.pose.num_inliers() << ',' << r.tracker_ms << ','
            << r.depth_ms << ',' << r.budget_ms << ',' << r.optimiser_ms << '\n';
    const TimeNs now = steady_now_ns();
    if (progress_s > 0 && now - last_progress >= s_to_ns(progress_s)) {
      last_progress = now;
      std::string err;
      if (auto g = gt_at(r.stamp_ns); g && T) {
        if (!T_gt_world) T_gt_world = *g * T->inverse();
        err = fmt::format(", pose error {:.3f} m (start-aligned)", ((*T_gt_world * *T).translation() - g->translation()).norm());
      }
      std::fprintf(stderr, "inprocess: %zu frames, %.1f frames/s, %s, %u inliers%s\n", n,
                   static_cast<double>(n) / ns_to_s(now - wall0), msg::name(r.pose.state()), r.pose.num_inliers(),
                   err.c_str());
    }
  };
  auto result = pipeline::run_dataset(input, options, run);
  if (!result) { std::fprintf(stderr, "error: %s\n", result.message().c_str()); return 1; }
  const double wall = ns_to_s(steady_now_ns() - wall0);

  std::vector<double> opt_ms, trk_ms, dep_ms, bud_ms;
  std::size_t tracked = 0, degraded = 0, lost = 0, initialising = 0, sel = 0, feats = 0;
  for (const auto& f : result->frames) {
    opt_ms.push_back(f.optimiser_ms);
    trk_ms.push_back(f.tracker_ms);
    dep_ms.push_back(f.depth_ms);
    bud_ms.push_back(f.budget_ms);
    switch (f.pose.state()) {
      case msg::TRACKING_INITIALISING: ++initialising; break;
      case msg::TRACKING_LOST: ++lost; break;
      case msg::TRACKING_DEGRADED: ++degraded; break;
      default: ++tracked; break;  // METRIC, UP_TO_SCALE, RELOCALISED
    }
    sel += f.selected;
    feats += f.features;
  }
  const std::size_t processed = result->frames.size() + result->frames_without_pose;
  if (processed == 0) {
    // Nothing ran: say why instead of "0 frames", exit 0.
    const double span_s = ns_to_s(result->last_stamp_ns - result->first_stamp_ns);
    if (result->first_stamp_ns == 0)
      std::fprintf(stderr, "error: %s: no image in the data; no frame processed\n", input.c_str());
    else if (start_s > 0 && start_s > span_s)
      std::fprintf(stderr, "error: --start %g s is past the end of the data (%s spans %.3f s); no frame processed\n",
                   start_s, input.c_str(), span_s);
    else
      std::fprintf(stderr, "error: %s: no frame between --start %g s and --end %g s (the data spans %.3f s)\n",
                   input.c_str(), start_s, end_s, span_s);
    return 1;
  }
  const double nf = std::max<double>(1, static_cast<double>(result->frames.size()));
  auto mean = [&](const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / nf; };
  std::printf("frames: %zu with a pose (%zu tracked, %zu degraded, %zu lost, %zu initialising), %zu without; "
              "%.1f frames/s\n",
              result->frames.size(), tracked, degraded, lost, initialising, result->frames_without_pose,
              static_cast<double>(result->frames.size()) / std::max(wall, 1e-9));
  if (result->bad_images)
    std::printf("images skipped (unreadable, warned above): %zu\n", result->bad_images);
  if (!dropouts.empty())
    std::printf("dropouts: %zu images withheld, %zu blacked out, %zu scans withheld\n",
                result->dropouts.images_withheld, result->dropouts.images_blacked, result->dropouts.scans_withheld);
  if (!result->extrinsics_refinement.empty())
    std::printf("extrinsics refinement (camera rotations against the calibration): %s\n",
                result->extrinsics_refinement.c_str());
  const bool never_tracked = tracked + degraded + lost == 0;
  if (never_tracked)
    std::printf("tracking never initialised: no frame of the %zu has a tracked pose (all INITIALISING)\n",
                result->frames.size());
  std::printf("features per frame: %.0f published, %.0f selected\n", static_cast<double>(feats) / nf,
              static_cast<double>(sel) / nf);
  std::printf("ms per frame (mean, all cameras): tracker %.2f, depth %.2f, budget %.3f, optimiser %.2f (p90 %.2f)\n",
              mean(trk_ms), mean(dep_ms), mean(bud_ms), mean(opt_ms), percentile(opt_ms, 0.9));
  if (gt && never_tracked) {
    std::printf("ATE: not computed: tracking never initialised\n");
  } else if (gt) {
    eval::EvaluationConfig ec;
    ec.align = metric ? eval::AlignMode::se3 : eval::AlignMode::sim3;
    auto e = eval::evaluate(*gt, est, ec);
    if (!e && metric) {  // a straight run: Umeyama's rotation is undetermined; anchor at the first pose
      std::printf("ATE: %s alignment impossible (%s); using origin alignment\n", eval::to_string(ec.align),
                  e.message().c_str());
      ec.align = eval::AlignMode::origin;
      e = eval::evaluate(*gt, est, ec);
    }
    if (!e) {
      std::printf("ATE: not computed: %s\n", e.message().c_str());
    } else {
      std::printf("ATE (%s alignment): RMSE %.4f m, mean %.4f m, max %.4f m over %zu poses; scale %.5f\n",
                  eval::to_string(ec.align), e->stats.rmse, e->stats.mean, e->stats.max, e->stats.count,
                  e->alignment.scale);
    }
  }
  return never_tracked ? 3 : 0;
}
