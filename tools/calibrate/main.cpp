// omnislam-calibrate: camera intrinsics of any of our models from folders of
// checkerboard images, one folder per camera; --compare fits several models
// on the same corners and prints them side by side. Every option and output
// file: docs/calibration.md.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "common/calib/calibrate.hpp"
#include "common/calib/extrinsics.hpp"
#include "common/calib/image_folder.hpp"
#include "common/calib/report.hpp"
#include "common/camera/rig_io.hpp"
#include "common/core/cli.hpp"

namespace {

using namespace omnislam;
using namespace omnislam::calib;

struct Arguments {
  std::vector<std::string> image_dirs;
  std::string board = "";
  double square_m = 0;
  std::string model = "double-sphere";
  std::string compare;
  std::vector<std::string> references;
  std::string out_dir = "calibration";
  FitOptions fit;
  DetectOptions detect;
  bool quiet = false;
};

Result<BoardSpec> parse_board(const std::string& text, double square_m) {
  BoardSpec b;
  b.square_m = square_m;
  const auto x = text.find('x');
  try {
    size_t used = 0;
    if (x == std::string::npos) throw std::invalid_argument("no x");
    b.cols = std::stoi(text.substr(0, x), &used);
    if (used != x) throw std::invalid_argument("cols");
    b.rows = std::stoi(text.substr(x + 1), &used);
    if (used != text.size() - x - 1) throw std::invalid_argument("rows");
  } catch (const std::exception&) {
    return fail(fmt::format("--board: expected COLSxROWS inner corners (e.g. 8x5), got '{}'", text));
  }
  if (Status s = b.validate(); !s) return fail("--board/--square: " + s.message());
  return b;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

/// A Kalibr camchain (has a cam0 entry with camera_model) or our rig YAML.
Result<Rig> read_reference(const std::string& path) {
  std::ifstream f(path);
  if (!f) return fail(fmt::format("{}: cannot open", path));
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string text = ss.str();
  if (text.find("omnislam_rig_version") != std::string::npos) return parse_rig_yaml(text, path);
  return parse_kalibr_camchain(text, path);
}

Status write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) return fail(fmt::format("{}: cannot write", path));
  return ok_status();
}

int run(const Arguments& a) {
  auto board = parse_board(a.board, a.square_m);
  if (!board) {
    std::cerr << "omnislam-calibrate: " << board.message() << "\n";
    return 2;
  }
  std::vector<std::string> models = a.compare.empty() ? std::vector<std::string>{a.model}
                                                      : split(a.compare);
  for (const std::string& m : models) {
    FitOptions o = a.fit;
    o.model = m;
    if (Status s = o.validate(); !s) {
      std::cerr << "omnislam-calibrate: " << (a.compare.empty() ? "--model" : "--compare") << ": "
                << s.message() << "\n";
      return 2;
    }
  }
  auto say = [&](const std::string& s) {
    if (!a.quiet) std::cerr << s << "\n";
  };
  std::vector<Rig> refs;
  for (const std::string& r : a.references) {
    auto rig = read_reference(r);
    if (!rig) {
      std::cerr << "omnislam-calibrate: --reference: " << rig.message() << "\n";
      return 2;
    }
    refs.push_back(*rig);
  }

  // Detection, per camera.
  std::vector<FolderViews> cams;
  for (size_t c = 0; c < a.image_dirs.size(); ++c) {
    say(fmt::format("cam{}: detecting the board ({}) in {}", c, board->describe(),
                    a.image_dirs[c]));
    auto views = detect_folder(a.image_dirs[c], *board, a.detect,
                               [&](const std::string& s) { say("  " + s); });
    if (!views) {
      std::cerr << "omnislam-calibrate: cam" << c << ": " << views.message() << "\n";
      return 1;
    }
    say(fmt::format("cam{}: board in {} of {} images", c, views->input.views.size(),
                    views->files.size()));
    if (static_cast<int>(views->input.views.size()) < a.fit.min_views) {
      std::cerr << fmt::format(
          "omnislam-calibrate: cam{}: too few views: the board was found in {} of {} images of "
          "{}; at least {} needed (--min-views)\n",
          c, views->input.views.size(), views->files.size(), a.image_dirs[c], a.fit.min_views);
      return 1;
    }
    cams.push_back(std::move(*views));
  }

  for (size_t c = 1; c < cams.size(); ++c) {
    if (cams[c].files.size() != cams[0].files.size()) {
      std::cerr << fmt::format(
          "omnislam-calibrate: cam{}: {} has {} images, cam0's {} has {}: with several cameras the "
          "k-th image (sorted by name) of every folder must be the same moment\n",
          c, a.image_dirs[c], cams[c].files.size(), a.image_dirs[0], cams[0].files.size());
      return 1;
    }
  }

  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(a.out_dir, ec);
  if (ec) {
    std::cerr << "omnislam-calibrate: --out " << a.out_dir << ": " << ec.message() << "\n";
    return 1;
  }
  std::string report;
  std::vector<std::vector<CalibrationResult>> results(models.size());
  for (size_t c = 0; c < cams.size(); ++c) {
    const CalibrationInput& in = cams[c].input;
    std::vector<CalibrationResult> column_results;
    std::vector<std::string> labels;
    for (size_t m = 0; m < models.size(); ++m) {
      FitOptions o = a.fit;
      o.model = models[m];
      o.progress = [&](const std::string& s) { say(fmt::format("cam{}: {}", c, s)); };
      auto r = calibrate(in, o);
      if (!r) {
        std::cerr << "omnislam-calibrate: cam" << c << ": " << r.message() << "\n";
        return 1;
      }
      results[m].push_back(*r);
      column_results.push_back(*r);
      labels.push_back(models[m]);
    }
    for (size_t i = 0; i < refs.size(); ++i) {
      if (c >= refs[i].cameras.size()) continue;
      auto r = evaluate_camera(in, refs[i].cameras[c].camera, a.fit);
      if (!r) {
        std::cerr << "omnislam-calibrate: --reference " << a.references[i] << ": cam" << c << ": "
                  << r.message() << "\n";
        return 1;
      }
      column_results.push_back(*r);
      labels.push_back(fs::path(a.references[i]).stem().string().substr(0, 22));
    }
    std::vector<Column> cols;
    for (size_t i = 0; i < column_results.size(); ++i) cols.push_back({labels[i], &column_results[i]});
    report += fmt::format("cam{} ({}, {}x{}, board in {} of {} images)\n", c, a.image_dirs[c],
                          in.width, in.height, in.views.size(), cams[c].files.size());
    report += format_side_by_side(cols);
    if (!refs.empty()) {
      report += "RMS px on the views that are inliers of both (ours vs reference):\n";
      for (size_t m = 0; m < models.size(); ++m)
        for (size_t i = models.size(); i < column_results.size(); ++i) {
          int n = 0;
          const double ours = common_inlier_rms(column_results[i], column_results[m], &n);
          const double theirs = common_inlier_rms(column_results[m], column_results[i]);
          report += fmt::format("  {} {:.4f} vs {} {:.4f} over {} views\n", labels[m], ours,
                                labels[i], theirs, n);
        }
    }
    for (const auto& [file, reason] : cams[c].rejected)
      report += fmt::format("  not used: {}: {}\n", file, reason);
    for (const CalibrationResult& r : column_results)
      if (!r.covariance_note.empty()) report += "  note: " + r.covariance_note + "\n";
    report += "\n";
  }

  // Files per model.
  for (size_t m = 0; m < models.size(); ++m) {
    const fs::path dir = fs::path(a.out_dir) / models[m];
    fs::create_directories(dir, ec);
    std::vector<std::string> names;
    std::vector<const CalibrationResult*> rs;
    for (size_t c = 0; c < cams.size(); ++c) {
      names.push_back(fmt::format("cam{}", c));
      rs.push_back(&results[m][c]);
      double covered = 0;
      const cv::Mat heat =
          coverage_heat_map(cams[c].input, results[m][c], cams[c].first_image, 16, &covered);
      const std::string png = (dir / fmt::format("coverage_cam{}.png", c)).string();
      if (Status s = write_png(heat, png); !s) {
        std::cerr << "omnislam-calibrate: " << s.message() << "\n";
        return 1;
      }
      report += fmt::format("{} cam{}: corners cover {:.0f} % of the image ({})\n", models[m], c,
                            100 * covered, png);
    }
    Rig rig = rig_of(names, rs);
    // Extrinsics: every camera against cam0 over the moments both see the board.
    auto moments_of = [&](size_t c) {
      CameraCalibration cc{&cams[c].input, &results[m][c], {}};
      for (const View& v : cams[c].input.views) {
        const auto it = std::find(cams[c].files.begin(), cams[c].files.end(), v.name);
        cc.moment.push_back(static_cast<int>(it - cams[c].files.begin()));
      }
      return cc;
    };
    bool extrinsics_ok = true;
    for (size_t c = 1; c < cams.size(); ++c) {
      auto e = calibrate_pair(moments_of(0), moments_of(c), a.fit.huber_px);
      if (!e) {
        report += fmt::format("{} cam{}: no extrinsics: {}\n", models[m], c, e.message());
        extrinsics_ok = false;
        continue;
      }
      rig.cameras[c].T_rig_cam = e->T_cam_i_cam_j;
      const Eigen::Vector3d t = e->T_cam_i_cam_j.translation();
      const Eigen::AngleAxisd aa(e->T_cam_i_cam_j.linear());
      report += fmt::format(
          "{} T_cam0_cam{}: t [{:.4f}, {:.4f}, {:.4f}] m, rotation {:.3f} deg about [{:.3f}, "
          "{:.3f}, {:.3f}]; {} moments, RMS {:.3f} px (initial spread {:.2f} deg, {:.1f} mm)\n",
          models[m], c, t.x(), t.y(), t.z(), aa.angle() * 180 / M_PI, aa.axis().x(), aa.axis().y(),
          aa.axis().z(), e->moments, e->rms_px, e->spread_deg, e->spread_m * 1000);
    }
    // Without every extrinsic, one file per camera (never a rig with a made-up pose).
    std::vector<std::pair<Rig, std::string>> outputs;
    if (extrinsics_ok) {
      outputs.emplace_back(rig, "");
    } else {
      for (size_t c = 0; c < cams.size(); ++c) {
        Rig one;
        one.cameras.push_back(rig.cameras[c]);
        one.cameras[0].T_rig_cam = Eigen::Isometry3d::Identity();
        outputs.emplace_back(one, fmt::format("_cam{}", c));
      }
    }
    for (const auto& [out_rig, suffix] : outputs) {
      const std::string rig_path = (dir / ("rig" + suffix + ".yaml")).string();
      if (Status s = write_rig_yaml(out_rig, rig_path); !s) {
        std::cerr << "omnislam-calibrate: " << s.message() << "\n";
        return 1;
      }
      const std::string kalibr_path = (dir / ("camchain" + suffix + ".yaml")).string();
      if (Status s = write_kalibr_camchain(out_rig, kalibr_path); !s)
        report += fmt::format("{}: no Kalibr camchain: {}\n", models[m], s.message());
      else
        report += fmt::format("{}: wrote {} and {}\n", models[m], rig_path, kalibr_path);
    }
  }
  const std::string report_path = (fs::path(a.out_dir) / "report.txt").string();
  if (Status s = write_text(report_path, report); !s) {
    std::cerr << "omnislam-calibrate: " << s.message() << "\n";
    return 1;
  }
  std::cout << report << "report: " << report_path << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments a;
  CLI::App app{
      "omnislam-calibrate: camera intrinsics of any of our camera models from checkerboard "
      "images (docs/calibration.md)."};
  app.add_option("--images", a.image_dirs,
                 "folder of one camera's checkerboard images (*.png, *.jpg); repeat for more "
                 "cameras (cam0, cam1, ... in this order): the k-th image (sorted by name) of "
                 "every folder is one moment, and T_cam0_camI comes from the moments where both "
                 "see the board")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--board", a.board, "inner corners of the checkerboard, COLSxROWS (e.g. 8x5)")
      ->required();
  app.add_option("--square", a.square_m, "side of one checkerboard square, m")
      ->required()
      ->check(cli::above(0));
  app.add_option("--model", a.model,
                 "camera model to fit: " + fmt::format("{}", fmt::join(camera_model_names(), ", ")))
      ->capture_default_str();
  app.add_option("--compare", a.compare,
                 "comma-separated models to fit on the same corners and print side by side "
                 "(replaces --model), e.g. double-sphere,eucm,mei,equisolid");
  app.add_option("--reference", a.references,
                 "a calibration to compare with on the same frames (Kalibr camchain or our rig "
                 "YAML; its camera i goes with the i-th --images); repeatable");
  app.add_option("--out", a.out_dir,
                 "output folder: report.txt and per model <model>/rig.yaml, camchain.yaml, "
                 "coverage_cam<i>.png")
      ->capture_default_str();
  app.add_option("--huber-px", a.fit.huber_px, "Huber loss scale on corner errors, px")
      ->capture_default_str()
      ->check(cli::above(0));
  app.add_option("--outlier-factor", a.fit.outlier_image_factor,
                 "a view whose RMS is above this times the median view RMS (and above "
                 "--min-outlier-rms-px) is an outlier")
      ->capture_default_str()
      ->check(cli::above(1));
  app.add_option("--min-outlier-rms-px", a.fit.min_outlier_rms_px,
                 "views at or below this RMS are never outliers, px")
      ->capture_default_str()
      ->check(cli::at_least(0));
  app.add_option("--outlier-corner-px", a.fit.outlier_corner_px,
                 "a single corner with a larger error is dropped from the fit, px")
      ->capture_default_str()
      ->check(cli::above(0));
  app.add_option("--min-views", a.fit.min_views, "fewest views (images with a board) to fit")
      ->capture_default_str()
      ->check(CLI::Range(3, 100000));
  app.add_option("--max-edge-width-px", a.detect.max_edge_width_px,
                 "a board whose edges are wider than this is rejected as blurred, px")
      ->capture_default_str()
      ->check(cli::above(0));
  app.add_option("--min-contrast", a.detect.min_contrast,
                 "a board with less contrast between its squares is rejected, grey levels")
      ->capture_default_str()
      ->check(cli::at_least(0));
  app.add_option("--border-margin-px", a.detect.border_margin_px,
                 "a board with a corner this close to the image border is rejected as partial, px")
      ->capture_default_str()
      ->check(cli::at_least(0));
  app.add_flag("--subpix", a.detect.subpix_refine,
               "refine the corners with cv::cornerSubPix (better on sharp rendered images, worse "
               "on the Theta S frames; docs/calibration.md)");
  app.add_flag("--quiet", a.quiet, "no progress lines on stderr");
  if (auto rc = cli::parse(app, argc, argv)) return *rc;
  return run(a);
}
