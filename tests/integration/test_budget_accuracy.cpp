// The feature budget against all features, on the whole in-process pipeline
// (trackers -> depth -> budget manager -> optimiser) over a simulated
// ladybug5 sequence with ground truth: the budget-limited run must stay close
// to the all-features run in ATE while the optimiser gets fewer observations.
//   CI set (label unit):   ladybug5 x0.25, 3 s, B = 150 (the trackers offer ~240 per frame)
//   long   (label long):   ladybug5 x0.5, 12 s, B = 600 (~1000 offered), the case
// The bounds are the measured ratios with a margin (docs/budget.md has the table).
#include <gtest/gtest.h>

#include <cstdio>

#include "common/eval/evaluate.hpp"
#include "common/eval/trajectory_io.hpp"
#include "common/msg/rig_calibration.hpp"
#include "tests/integration/pipeline_fixture.hpp"

namespace omnislam::integration {
namespace {

struct Run {
  double ate_rmse_m = 0;
  double observations_per_frame = 0;
  double optimiser_ms = 0;
  std::size_t frames = 0, lost = 0;
};

Run run_budget(const std::string& seq, int budget, eval::AlignMode align) {
  pipeline::PipelineOptions o;
  o.budget.budget.total_budget = budget;
  auto r = pipeline::run_dataset(seq, o);
  EXPECT_TRUE(r.ok()) << r.message();
  Run out;
  if (!r.ok()) return out;
  eval::Trajectory est;
  est.source = "budget " + std::to_string(budget);
  est.has_stamps = true;
  for (const auto& f : r->frames) {
    out.observations_per_frame += static_cast<double>(f.selected);
    out.optimiser_ms += f.optimiser_ms;
    out.lost += f.pose.state() == msg::TRACKING_LOST;
    auto T = msg::from_msg(f.pose.T_world_rig(), "RigPose");
    if (T && f.pose.state() != msg::TRACKING_INITIALISING) est.poses.push_back({f.stamp_ns, *T});
  }
  out.frames = r->frames.size();
  out.observations_per_frame /= std::max<double>(1, static_cast<double>(out.frames));
  out.optimiser_ms /= std::max<double>(1, static_cast<double>(out.frames));
  auto gt = eval::read_tum(seq + "/groundtruth_tum.txt");
  EXPECT_TRUE(gt.ok()) << gt.message();
  eval::EvaluationConfig ec;
  ec.align = align;
  auto e = eval::evaluate(*gt, est, ec);
  EXPECT_TRUE(e.ok()) << e.message();
  if (e.ok()) out.ate_rmse_m = e->stats.rmse;
  std::printf("budget %4d: ATE %.4f m (%s), %.0f observations/frame, optimiser %.2f ms/frame, %zu frames, %zu lost\n",
              budget, out.ate_rmse_m, eval::to_string(align), out.observations_per_frame, out.optimiser_ms, out.frames,
              out.lost);
  return out;
}

void compare(const std::string& seq, int budget, eval::AlignMode align, double max_ratio) {
  const Run all = run_budget(seq, 0, align);
  const Run limited = run_budget(seq, budget, align);
  ASSERT_GT(all.frames, 0u);
  EXPECT_EQ(limited.frames, all.frames);
  EXPECT_EQ(limited.lost, 0u);
  // The optimiser's work drops: the budget binds.
  EXPECT_LE(limited.observations_per_frame, budget);
  EXPECT_LT(limited.observations_per_frame, 0.8 * all.observations_per_frame);
  // The pose stays close to the all-features one.
  EXPECT_LE(limited.ate_rmse_m, max_ratio * all.ate_rmse_m)
      << "budget " << budget << ": " << limited.ate_rmse_m << " m vs all features " << all.ate_rmse_m << " m";
}

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("omnislam_integration_" + name)).string();
}

#ifndef OMNISLAM_BUDGET_LONG
TEST(BudgetAccuracy, ABudgetOf150StaysCloseToAllFeaturesOnAShortLadybug5Segment) {
  // 3 s of a nearly straight road: origin alignment (Umeyama is degenerate on a line).
  const std::string seq = simulate(tmp("seq_budget_ci"), 3.0, 11);
  compare(seq, 150, eval::AlignMode::origin, 1.8);
}
#else
TEST(BudgetAccuracy, ABudgetOf600StaysCloseToAllFeaturesAtHalfResolution) {
  const std::string dir = tmp("seq_budget_long");
  if (!std::filesystem::exists(dir + "/rig.yaml")) {
    Child sim({OMNISLAM_SIMULATE, "--preset", "ladybug5", "--scale", "0.5", "--duration", "12", "--trajectory", "loop",
               "--seed", "5", "--lidar-beams", "32", "--out", dir},
              {}, dir + ".log");
    ASSERT_EQ(sim.wait(std::chrono::seconds(1800)), 0) << sim.output();
  }
  compare(dir, 600, eval::AlignMode::se3, 1.5);
}
#endif

}  // namespace
}  // namespace omnislam::integration
