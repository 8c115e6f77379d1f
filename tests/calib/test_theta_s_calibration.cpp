// Real data: the Ricoh Theta S front and back lenses (shared/data/theta_s,
// from RobInLabUJI/ricoh_camera, Apache-2.0; 8x5 inner corners, 0.03 m).
// DS, EUCM, Mei and equisolid+distortion fitted by omnislam::calib, side by
// side with Kalibr's calibrations of the same lenses evaluated on the same
// corners (poses refitted, intrinsics fixed): our RMS is no worse than
// Kalibr's on the views both keep, the principal points agree, and the
// fitted models agree with Kalibr's on bearings.
#include <cmath>
#include <iostream>
#include <map>

#include <gtest/gtest.h>

#include "common/calib/calibrate.hpp"
#include "common/calib/image_folder.hpp"
#include "common/calib/report.hpp"
#include "common/camera/rig_io.hpp"
#include "tests/support/test_data.hpp"

namespace omnislam {
namespace {

const calib::FolderViews& views(const std::string& lens) {
  static std::map<std::string, calib::FolderViews> cache;
  auto it = cache.find(lens);
  if (it != cache.end()) return it->second;
  auto v = calib::detect_folder(test::test_data("theta_s/" + lens), calib::BoardSpec{8, 5, 0.03}, {});
  EXPECT_TRUE(v) << v.message();
  return cache[lens] = v ? *v : calib::FolderViews{};
}

Camera kalibr(const std::string& file) {
  auto rig = read_kalibr_camchain(test::test_data("theta_s/calibration/" + file));
  EXPECT_TRUE(rig) << rig.message();
  return rig ? rig->cameras[0].camera : Camera();
}

double max_bearing_deg(const Camera& a, const Camera& b, double cx, double cy, double r1) {
  double worst = 0;
  for (double v = cy - r1; v <= cy + r1; v += 4)
    for (double u = cx - r1; u <= cx + r1; u += 4) {
      if (std::hypot(u - cx, v - cy) >= r1) continue;
      Eigen::Vector3d ba, bb;
      if (!a.unproject({u, v}, &ba) || !b.unproject({u, v}, &bb)) continue;
      worst = std::max(worst, std::acos(std::clamp(ba.dot(bb), -1.0, 1.0)));
    }
  return worst * 180 / M_PI;
}

struct Lens {
  const char* name;
  size_t min_views;      // README: SB finds the board in 32/33 front, 33/33 back
  double max_rms_px;     // ~2x our measured overall RMS
};

void PrintTo(const Lens& l, std::ostream* os) { *os << l.name; }

class ThetaSCalibration : public ::testing::TestWithParam<Lens> {};

TEST_P(ThetaSCalibration, OurFitsAreNoWorseThanKalibrsOnTheSameFrames) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Lens& lens = GetParam();
  const std::string L = lens.name;
  const calib::FolderViews& v = views(L);
  ASSERT_GE(v.input.views.size(), lens.min_views);
  struct Pair {
    const char* model;
    const char* kalibr_file;  // same model by Kalibr (Mei: omni-radtan; equisolid: vs DS)
    double centre_px, bearing_deg;  // limits, ~2x measured (front, back)
  };
  // Kalibr's calibrations come from another capture (large board), so the
  // lens, not these frames. Measured: DS/EUCM centres 0.7 (front) / 1.2-1.3
  // (back) px from Kalibr's, bearings within 0.34 / 0.52-0.71 deg; Mei and
  // equisolid, whose tangential terms trade with the centre, 3.2-4.1 / 1.3-2.0
  // px and 1.2-1.36 / 0.52-0.72 deg.
  const Pair pairs[] = {
      {"double-sphere", "kalibr_ds-none_", 2.6, 1.4},
      {"eucm", "kalibr_eucm-none_", 2.6, 1.4},
      {"mei", "kalibr_omni-radtan_", 8.0, 2.7},
      {"equisolid", "kalibr_ds-none_", 8.0, 2.7},
  };
  std::vector<calib::CalibrationResult> results;
  std::vector<std::string> labels;
  for (const Pair& p : pairs) {
    calib::FitOptions o;
    o.model = p.model;
    auto ours = calib::calibrate(v.input, o);
    ASSERT_TRUE(ours) << ours.message();
    const Camera ref_cam = kalibr(std::string(p.kalibr_file) + L + ".yaml");
    auto ref = calib::evaluate_camera(v.input, ref_cam, o);
    ASSERT_TRUE(ref) << ref.message();
    int n = 0;
    const double rms_ours = calib::common_inlier_rms(*ref, *ours, &n);
    const double rms_ref = calib::common_inlier_rms(*ours, *ref);
    const auto pr = ref_cam.model().params_vector();
    const auto po = ours->params;
    const int ic = std::string(p.model) == "equisolid" ? 1 : 2;
    const double dc = std::hypot(po[ic] - pr[2], po[ic + 1] - pr[3]);
    const double deg = max_bearing_deg(ours->camera, ref_cam, pr[2], pr[3], 250);
    std::cout << "[theta_s calib] " << L << " " << p.model << ": ours " << rms_ours << " px vs "
              << p.kalibr_file << L << " " << rms_ref << " px over " << n << " common views ("
              << ours->inlier_views << "/" << v.input.views.size() << " inliers); centre "
              << dc << " px apart; bearings within 250 px agree to " << deg << " deg\n";
    EXPECT_GE(n, static_cast<int>(v.input.views.size()) - 3) << p.model;
    EXPECT_LE(rms_ours, rms_ref) << p.model << ": our fit is worse than Kalibr's on these frames";
    EXPECT_LT(ours->overall_rms_px, lens.max_rms_px) << p.model;
    EXPECT_LT(dc, p.centre_px) << p.model;
    EXPECT_LT(deg, p.bearing_deg) << p.model;
    results.push_back(*ours);
    labels.push_back(p.model);
    results.push_back(*ref);
    labels.push_back(std::string("kalibr ") + p.kalibr_file + L);
  }
  std::vector<calib::Column> cols;
  for (size_t i = 0; i < results.size(); ++i) cols.push_back({labels[i].substr(0, 22), &results[i]});
  std::cout << calib::format_side_by_side(cols);
}

INSTANTIATE_TEST_SUITE_P(Calib, ThetaSCalibration,
                         ::testing::Values(Lens{"front", 30, 0.35}, Lens{"back", 32, 0.45}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace omnislam
