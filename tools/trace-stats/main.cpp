// omnislam-trace-stats: poses delivered, sustained rate and latency
// percentiles (end to end and per stage, per camera) of a recording, from
// the Trace stamps of its RigPoses, FeatureSets and DepthSets
// (tools/trace-stats/trace_stats.hpp, docs/bench-pipeline.md).
#include <fstream>
#include <iostream>

#include <CLI/CLI.hpp>

#include "common/core/cli.hpp"

#include "tools/trace-stats/trace_stats.hpp"

using namespace omnislam;

int main(int argc, char** argv) {
  CLI::App app{"omnislam-trace-stats: poses delivered / frames, sustained frames/s and latency p50/p90/p99/max "
               "(source publish -> pose, per stage, per camera) from the Trace stamps of a recording"};
  std::string recording, json_path;
  std::uint64_t frames = 0;
  bool quiet = false, per_frame = false;
  trace_stats::Options options;
  app.add_option("recording", recording, "MCAP written by omnislam-record (RigPose; FeatureSets/DepthSets for the stages)")
      ->required()->check(CLI::ExistingFile);
  auto* fo = app.add_option("--frames-published", frames,
                            "frames the source published (default: the most images of one camera in the recording, "
                            "else the frames with a FeatureSet, else the poses)");
  app.add_option("--pose-topic", options.pose_topic, "RigPose topic")->capture_default_str();
  app.add_option("--warmup", options.warmup,
                 "leave frames with frame_seq < N out of the latency figures (counts and rate keep them)")
      ->capture_default_str();
  app.add_option("--json", json_path, "also write the figures as JSON to this file ('-' = stdout, no table)");
  app.add_flag("--quiet", quiet, "no table");
  app.add_flag("--frames", per_frame,
               "also print one line per posed frame (end to end, stages, publish spread, slowest camera): "
               "which frames make a high percentile");
  if (auto rc = omnislam::cli::parse(app, argc, argv)) return *rc;
  if (fo->count()) options.frames_published = frames;
  auto r = trace_stats::analyse(recording, options);
  if (!r) {
    std::cerr << "omnislam-trace-stats: " << r.message() << "\n";
    return 1;
  }
  const auto j = trace_stats::to_json(*r);
  if (json_path == "-") {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  if (!quiet) std::cout << trace_stats::to_table(*r);
  if (per_frame) std::cout << trace_stats::frames_table(*r);
  if (!json_path.empty()) {
    std::ofstream f(json_path);
    f << j.dump(2) << "\n";
    if (!f) {
      std::cerr << "omnislam-trace-stats: cannot write " << json_path << "\n";
      return 1;
    }
  }
  return 0;
}
