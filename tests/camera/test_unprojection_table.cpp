// The unprojection look-up table against the exact inverse: every pixel of
// the valid area is within 0.01 px (the table's bearing, projected exactly,
// lands within 0.01 px of the query pixel).
#include <random>

#include <gtest/gtest.h>

#include "common/camera/camera.hpp"
#include "common/camera/rig_io.hpp"
#include "common/camera/unprojection_table.hpp"
#include "tests/camera/camera_test_util.hpp"

namespace omnislam {
namespace {

struct TableError {
  double max_px = 0;
  double max_rad = 0;
  int samples = 0;
  int table_hits = 0;
};

TableError measure(const Camera& cam, int n) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> U(-0.5, cam.width() - 0.5), V(-0.5, cam.height() - 0.5);
  TableError e;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d uv(U(rng), V(rng));
    Eigen::Vector3d exact, fast;
    const bool ok = cam.unproject(uv, &exact);
    EXPECT_EQ(ok, cam.unproject_fast(uv, &fast)) << uv.transpose();
    if (!ok) continue;
    ++e.samples;
    Eigen::Vector3d dummy;
    e.table_hits += cam.table()->lookup(uv, &dummy);
    Eigen::Vector2d back;
    EXPECT_TRUE(cam.model().project(fast, &back));
    e.max_px = std::max(e.max_px, (back - uv).norm());
    e.max_rad = std::max(e.max_rad, test::angle_between(exact, fast));
  }
  return e;
}

void check(Camera cam, const std::string& what) {
  cam.build_unprojection_table();
  const TableError e = measure(cam, 200000);
  std::cout << "[table] " << what << " (" << cam.model().name() << ", step "
            << cam.table()->step_px() << " px, " << cam.table()->memory_bytes() / 1024
            << " KiB): max error " << e.max_px << " px, " << e.max_rad * 180 / M_PI * 3600
            << " arcsec over " << e.samples << " pixels (" << e.table_hits
            << " from the table, the rest exact next to the rim)\n";
  EXPECT_GT(e.samples, 10000);
  // Only cells next to the rim of the field of view fall back to the exact
  // inverse.
  EXPECT_GT(e.table_hits, e.samples * 0.9);
  EXPECT_LE(e.max_px, 0.01) << what;
}

template <class M>
Camera default_camera() {
  return make_default_camera<M>();
}

TEST(UnprojectionTable, PinholeRadtanWithin001Px) { check(default_camera<PinholeRadtan<double>>(), "default"); }
TEST(UnprojectionTable, KannalaBrandtWithin001Px) { check(default_camera<KannalaBrandt<double>>(), "default"); }
TEST(UnprojectionTable, EquisolidWithin001Px) { check(default_camera<Equisolid<double>>(), "default"); }
TEST(UnprojectionTable, MeiWithin001Px) { check(default_camera<Mei<double>>(), "default"); }

TEST(UnprojectionTable, ThetaSCalibrationsWithin001Px) {
  OMNISLAM_NEEDS_TEST_DATA();
  for (const char* f : {"kalibr_omni-radtan_front.yaml", "kalibr_omni-radtan_back.yaml"}) {
    auto rig = read_kalibr_camchain(test::test_data(std::string("theta_s/calibration/") + f));
    ASSERT_TRUE(rig) << rig.message();
    check(rig->cameras[0].camera, f);
  }
  auto cam = read_camodocal_yaml(test::test_data("theta_s/calibration/camodocal_mei_front.yaml"));
  ASSERT_TRUE(cam) << cam.message();
  check(cam->camera, "camodocal_mei_front");
}

// A coarse table trusts far fewer cells (its interpolation error is real and
// checked), yet the fallback keeps every answer within 0.01 px.
TEST(UnprojectionTable, CoarseTableFallsBackWhereItIsInaccurate) {
  Camera fine = default_camera<Mei<double>>();
  fine.build_unprojection_table(1.0);
  Camera coarse = default_camera<Mei<double>>();
  coarse.build_unprojection_table(32.0);
  std::cout << "[table] trusted cells: step 1 px " << fine.table()->trusted_fraction()
            << ", step 32 px " << coarse.table()->trusted_fraction() << "\n";
  EXPECT_LT(coarse.table()->trusted_fraction(), 0.5 * fine.table()->trusted_fraction());
  const TableError e = measure(coarse, 20000);
  EXPECT_LE(e.max_px, 0.01);
}

TEST(UnprojectionTable, PrepareBuildsOnlyForIterativeModels) {
  Camera ds = default_camera<DoubleSphere<double>>();
  ds.prepare_fast_unprojection();
  EXPECT_EQ(ds.table(), nullptr);
  Camera kb = default_camera<KannalaBrandt<double>>();
  kb.prepare_fast_unprojection();
  EXPECT_NE(kb.table(), nullptr);
}

}  // namespace
}  // namespace omnislam
