// The tracker on real images (Theta S fisheye: RobInLabUJI/ricoh_camera,
// Apache-2.0; nuScenes v1.0-mini frame: CC BY-NC-SA 4.0, tests only) and on
// exact synthetic motion (a real image turned by a known rotation through
// the camera model: every feature's true new pixel is known).
#include <filesystem>
#include <set>

#include <unistd.h>

#include <Eigen/Geometry>

#include "tests/tracking/tracking_test_util.hpp"

namespace omnislam::tracking {
namespace {

using test::read_gray;

Tracker make(const Camera& cam, TrackerConfig cfg = {}) {
  auto t = Tracker::create(cam, 3, cfg);
  EXPECT_TRUE(t) << t.message();
  return std::move(*t);
}

TEST(Tracker, FeatureIdsCarryTheCameraIndex) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Camera cam = test::theta_front();
  Tracker t = make(cam);
  auto f = t.process(read_gray("theta_s/front/front0000.png"), 1);
  ASSERT_TRUE(f) << f.message();
  ASSERT_FALSE(f->features.empty());
  for (const auto& x : f->features) {
    EXPECT_EQ(x.id >> 56, 3u);
    EXPECT_EQ(camera_of_feature(x.id), 3);
  }
}

TEST(Tracker, ThetaSFisheyeBorderIsMasked) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Camera cam = test::theta_front(300);
  TrackerConfig cfg;
  cfg.default_quota = 100000;
  Tracker t = make(cam, cfg);
  const cv::Mat img = read_gray("theta_s/front/front0000.png");
  auto f = t.process(img, 1);
  ASSERT_TRUE(f) << f.message();
  EXPECT_GT(f->features.size(), 100u);
  const auto& a = cam.valid_area();
  double border_sum = 0;
  int border_n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (std::hypot(x - a.circle_cx, y - a.circle_cy) > 330) border_sum += img.at<std::uint8_t>(y, x), ++border_n;
  const double border_mean = border_sum / border_n;
  EXPECT_LT(border_mean, 1.0);
  for (const auto& x : f->features) {
    const double r = std::hypot(x.u - a.circle_cx, x.v - a.circle_cy);
    EXPECT_LE(r, a.circle_radius - cfg.circle_margin_px + 1e-3) << x.u << "," << x.v;
    // Independent of the calibration: the feature does not sit in the black
    // border of the lens (measured: mean grey 0.26 beyond 330 px from the
    // centre, 2.2 at 320..330 px; the darkest scene corners are ~9).
    const cv::Rect box(static_cast<int>(x.u) - 4, static_cast<int>(x.v) - 4, 9, 9);
    EXPECT_GT(cv::mean(img(box))[0], border_mean + 4.0) << x.u << "," << x.v;
    // And its bearing is the camera's unprojection of its pixel.
    Eigen::Vector3d b;
    ASSERT_TRUE(cam.unproject({x.u, x.v}, &b));
    EXPECT_LT((b.cast<float>() - x.bearing_cam).norm(), 1e-4);
  }
  // Some features are far out, beyond 80 deg from the axis (> 160 deg lens).
  int wide = 0;
  for (const auto& x : f->features) wide += std::acos(x.bearing_cam.z()) > 80 * M_PI / 180;
  EXPECT_GT(wide, 5);
}

TEST(Tracker, ThetaSTracksBetweenTwoFrames) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Camera cam = test::theta_front();
  TrackerConfig cfg;
  cfg.default_quota = 100000;
  Tracker t = make(cam, cfg);
  auto f0 = t.process(read_gray("theta_s/front/front0000.png"), 1);
  ASSERT_TRUE(f0) << f0.message();
  auto f1 = t.process(read_gray("theta_s/front/front0003.png"), 2);
  ASSERT_TRUE(f1) << f1.message();
  const auto& c = f1->counts;
  // The room is static, only the board and the person move: most tracks survive.
  EXPECT_GT(c.tracked_in, 100);
  EXPECT_GT(c.tracked, c.tracked_in / 2) << "klt " << c.lost_klt << " fb " << c.lost_fb << " ransac "
                                         << c.lost_ransac << " crowded " << c.lost_crowded;
  int kept = 0;
  for (const auto& x : f1->features) kept += x.age == 1;
  EXPECT_EQ(kept, c.tracked);
  // Static scene: a surviving track barely moves (median displacement < 2 px).
  std::map<std::uint64_t, Feature> before;
  for (const auto& x : f0->features) before[x.id] = x;
  std::vector<double> d;
  for (const auto& x : f1->features)
    if (x.age == 1) d.push_back(std::hypot(x.u - before[x.id].u, x.v - before[x.id].v));
  ASSERT_FALSE(d.empty());
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  EXPECT_LT(d[d.size() / 2], 2.0);
}

TEST(Tracker, NuscenesImagesGiveSaneCountsAndTrackThemselves) {
  OMNISLAM_NEEDS_TEST_DATA();
  for (const char* name : {"CAM_FRONT", "CAM_FRONT_LEFT", "CAM_FRONT_RIGHT", "CAM_BACK",
                           "CAM_BACK_LEFT", "CAM_BACK_RIGHT"}) {
    const auto nc = test::nuscenes(name);
    TrackerConfig cfg;
    cfg.default_quota = 100000;
    Tracker t = make(nc.camera, cfg);
    const cv::Mat img = read_gray(nc.image);
    auto f0 = t.process(img, 1);
    ASSERT_TRUE(f0) << f0.message();
    // 1600x900 on 80 px cells (20x12 = 240 cells, 4 each): a street scene fills most.
    EXPECT_GT(f0->features.size(), 300u) << name;
    EXPECT_LE(f0->features.size(), 240u * 4) << name;
    for (const auto& x : f0->features) {
      EXPECT_GE(x.u, cfg.border_margin_px);
      EXPECT_LE(x.u, img.cols - 1 - cfg.border_margin_px);
      EXPECT_TRUE(x.has_descriptor);
    }
    // The same image again: every track stays where it was.
    auto f1 = t.process(img, 2);
    ASSERT_TRUE(f1) << f1.message();
    EXPECT_EQ(f1->counts.tracked, f1->counts.tracked_in) << name;
    std::map<std::uint64_t, Feature> before;
    for (const auto& x : f0->features) before[x.id] = x;
    for (const auto& x : f1->features) {
      if (x.age == 0) continue;
      EXPECT_NEAR(x.u, before[x.id].u, 0.02);
      EXPECT_NEAR(x.v, before[x.id].v, 0.02);
      // ORB of the same patch: computed at detection, carried along.
      EXPECT_EQ(x.descriptor, before[x.id].descriptor);
    }
  }
}

// KLT against the exact motion: the image turned by a known rotation through
// the camera model; a feature at u0 must land at pi(R pi^-1(u0)).
// Bilinear resampling of the turned view and the non-affine warp inside a
// KLT window near a fisheye's edge cost accuracy: `min_within` of the tracks
// within 0.5 px of the exact pixel, all within 1 px.
// `edge_tracks` of the tracks lie beyond `edge_deg` from the optical axis.
void check_rotation(const Camera& cam, const cv::Mat& img, const Eigen::Matrix3d& R, double min_tracked,
                    double min_within, double edge_deg = 0, int edge_tracks = 0) {
  TrackerConfig cfg;
  cfg.default_quota = 100000;
  // KLT's own precision: the anchored refinement (on by default) is tested in
  // test_anchor.cpp; on this two-frame fisheye rotation it keeps fewer edge
  // tracks within 0.5 px (5 of 8 instead of >= 6.4, docs/tracker.md).
  cfg.anchor_refinement = false;
  auto tr = Tracker::create(cam, 0, cfg);
  ASSERT_TRUE(tr) << tr.message();
  // Both frames through the same resampling (remap by the identity first), so
  // they have the same blur.
  const cv::Mat frame0 = test::rotate_view(img, cam, Eigen::Matrix3d::Identity());
  const cv::Mat frame1 = test::rotate_view(img, cam, R);
  auto f0 = tr->process(frame0, 1);
  ASSERT_TRUE(f0) << f0.message();
  auto f1 = tr->process(frame1, 2);
  ASSERT_TRUE(f1) << f1.message();
  std::map<std::uint64_t, Feature> before;
  for (const auto& x : f0->features) before[x.id] = x;
  int n = 0, within = 0, edge = 0, edge_within = 0;
  double worst = 0, widest = 0;
  for (const auto& x : f1->features) {
    if (x.age != 1) continue;
    Eigen::Vector2d expected;
    ASSERT_TRUE(test::rotated_pixel(cam, R, before[x.id].u, before[x.id].v, &expected));
    const double e = std::hypot(x.u - expected.x(), x.v - expected.y());
    ++n;
    within += e <= 0.5;
    worst = std::max(worst, e);
    const double angle_deg = std::acos(std::clamp(double(x.bearing_cam.z()), -1.0, 1.0)) * 180 / M_PI;
    widest = std::max(widest, angle_deg);
    if (angle_deg > edge_deg) {
      ++edge;
      edge_within += e <= 0.5;
    }
  }
  if (edge_tracks > 0) {
    EXPECT_GE(edge, edge_tracks) << "tracks beyond " << edge_deg << " deg; widest " << widest << " deg";
    EXPECT_GE(edge_within, 0.8 * edge) << "edge tracks within 0.5 px";  // measured 7 of 8
  }
  const auto& c = f1->counts;
  EXPECT_GT(n, min_tracked * c.tracked_in) << "klt " << c.lost_klt << " fb " << c.lost_fb << " ransac "
                                           << c.lost_ransac;
  EXPECT_GE(within, min_within * n) << "worst " << worst << " px";
  EXPECT_LE(worst, 1.0);
  // A pure rotation is one epipolar geometry: RANSAC keeps (almost) everything.
  EXPECT_LE(c.lost_ransac, 0.02 * c.tracked_in);
}

TEST(Tracker, KltFollowsAnExactRotationOfANuscenesImage) {
  OMNISLAM_NEEDS_TEST_DATA();
  const auto nc = test::nuscenes("CAM_FRONT");
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  check_rotation(nc.camera, read_gray(nc.image), R, 0.8, 0.98);
}

TEST(Tracker, KltFollowsAnExactRotationOfAThetaSFisheyeImage) {
  OMNISLAM_NEEDS_TEST_DATA();
  // 2 deg about the optical axis and 1 deg sideways: near the edge of the
  // > 180 deg lens the pixel motion differs strongly from the centre's.
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(0.017, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  // Tracks survive at the edge of the lens: beyond 90 deg from the axis.
  check_rotation(test::theta_front(), read_gray("theta_s/front/front0000.png"), R, 0.7, 0.95, 90.0, 5);
}

TEST(Tracker, QuotaCapsThePublishedFeaturesAndSpreadsThem) {
  OMNISLAM_NEEDS_TEST_DATA();
  const auto nc = test::nuscenes("CAM_FRONT");
  TrackerConfig cfg;
  cfg.default_quota = 50;
  Tracker t = make(nc.camera, cfg);
  auto f = t.process(read_gray(nc.image), 1);
  ASSERT_TRUE(f) << f.message();
  EXPECT_EQ(f->features.size(), 50u);
  EXPECT_EQ(f->quota, 50u);
  EXPECT_GT(f->num_candidates, 300u);
  // An explicit quota wins over the default; live features are all kept.
  auto g = t.process(read_gray(nc.image), 2, 7u);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->features.size(), 7u);
  EXPECT_EQ(t.live_features().size(), g->num_candidates);
  // Spread: the 50 cover more than a quarter of the image's width and height.
  float umin = 1e9, umax = -1, vmin = 1e9, vmax = -1;
  for (const auto& x : f->features) {
    umin = std::min(umin, x.u), umax = std::max(umax, x.u);
    vmin = std::min(vmin, x.v), vmax = std::max(vmax, x.v);
  }
  EXPECT_GT(umax - umin, 0.5 * 1600);
  EXPECT_GT(vmax - vmin, 0.25 * 900);
}

TEST(Tracker, LiveCapHoldsAndKeepsTheFeaturesSpread) {
  OMNISLAM_NEEDS_TEST_DATA();
  const auto nc = test::nuscenes("CAM_FRONT");
  const cv::Mat img = read_gray(nc.image);
  TrackerConfig cfg;
  cfg.default_quota = 100000;
  auto cells_of = [&](const std::vector<Feature>& fs) {
    std::set<int> cells;
    for (const auto& x : fs)
      cells.insert(static_cast<int>(x.v) / cfg.cell_size_px * 1000 + static_cast<int>(x.u) / cfg.cell_size_px);
    return cells.size();
  };
  Tracker full = make(nc.camera, cfg);
  auto u = full.process(img, 1);
  ASSERT_TRUE(u) << u.message();
  const std::size_t cells_full = cells_of(u->features);
  ASSERT_GT(u->features.size(), 300u);
  // A cap of half the uncapped count: never more live, and every cell the
  // uncapped tracker occupies still gets features (the emptiest cells are
  // served first: a raster fill to max_per_cell would have stopped halfway
  // down the image, in about half the cells).
  cfg.max_live_features = static_cast<int>(u->features.size() / 2);
  Tracker capped = make(nc.camera, cfg);
  auto c = capped.process(img, 1);
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->features.size(), static_cast<std::size_t>(cfg.max_live_features));
  EXPECT_EQ(c->num_candidates, static_cast<std::uint32_t>(cfg.max_live_features));
  EXPECT_GE(cells_of(c->features), cells_full * 95 / 100) << cells_full;
  float vmax = 0;
  for (const auto& x : c->features) vmax = std::max(vmax, x.v);
  EXPECT_GT(vmax, 0.8 * img.rows);
  // The cap is on live features, tracked and new: an image shifted by 3 px
  // tracks them, and losses are refilled up to the cap, not beyond.
  cv::Mat shifted;
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 3, 0, 1, 0);
  cv::warpAffine(img, shifted, m, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  for (int k = 2; k < 6; ++k) {
    auto g = capped.process(k % 2 ? img : shifted, k);
    ASSERT_TRUE(g) << g.message();
    EXPECT_LE(g->num_candidates, static_cast<std::uint32_t>(cfg.max_live_features)) << k;
    EXPECT_GT(g->counts.tracked, cfg.max_live_features * 8 / 10) << k;
  }
  TrackerConfig bad;
  bad.max_live_features = -1;
  EXPECT_NE(bad.validate().message().find("max_live_features"), std::string::npos);
}

TEST(Tracker, SameImagesGiveTheSameFeatures) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Camera cam = test::theta_front();
  Tracker a = make(cam), b = make(cam);
  for (const char* f : {"front0000.png", "front0003.png", "front0006.png"}) {
    const cv::Mat img = read_gray(std::string("theta_s/front/") + f);
    auto ra = a.process(img, 1), rb = b.process(img, 1);
    ASSERT_TRUE(ra && rb);
    ASSERT_EQ(ra->features.size(), rb->features.size());
    for (std::size_t k = 0; k < ra->features.size(); ++k) {
      EXPECT_EQ(ra->features[k].id, rb->features[k].id);
      EXPECT_EQ(ra->features[k].u, rb->features[k].u);
      EXPECT_EQ(ra->features[k].v, rb->features[k].v);
    }
  }
}

TEST(Tracker, BadImagesAreRejectedAndTrackingGoesOn) {
  OMNISLAM_NEEDS_TEST_DATA();
  const Camera cam = test::theta_front();
  Tracker t = make(cam);
  const cv::Mat good = read_gray("theta_s/front/front0000.png");
  ASSERT_TRUE(t.process(good, 1));
  const std::pair<const char*, cv::Mat> bad[] = {
      {"empty", cv::Mat()},
      {"black", cv::Mat(640, 640, CV_8UC1, cv::Scalar(2))},
      {"saturated", cv::Mat(640, 640, CV_8UC1, cv::Scalar(255))},
      {"is 320x640", cv::Mat(640, 320, CV_8UC1, cv::Scalar(100))},
      {"8-bit grey", cv::Mat(640, 640, CV_8UC3, cv::Scalar(100, 100, 100))},
  };
  for (const auto& [what, img] : bad) {
    auto r = t.process(img, 2);
    ASSERT_FALSE(r) << what;
    EXPECT_NE(r.message().find(what), std::string::npos) << r.message();
    EXPECT_NE(r.message().find("camera 3"), std::string::npos) << r.message();
  }
  // The tracks of the last good image are still there.
  auto r = t.process(read_gray("theta_s/front/front0003.png"), 3);
  ASSERT_TRUE(r) << r.message();
  EXPECT_GT(r->counts.tracked, 50);
}

TEST(Tracker, UserMaskHidesTheRigBody) {
  OMNISLAM_NEEDS_TEST_DATA();
  const auto nc = test::nuscenes("CAM_FRONT");
  cv::Mat body(nc.camera.height(), nc.camera.width(), CV_8UC1, cv::Scalar(255));
  body(cv::Rect(0, 600, 1600, 300)).setTo(0);  // the bonnet
  TrackerConfig cfg;
  cfg.default_quota = 100000;
  auto t = Tracker::create(nc.camera, 0, cfg, body);
  ASSERT_TRUE(t) << t.message();
  auto f = t->process(read_gray(nc.image), 1);
  ASSERT_TRUE(f);
  ASSERT_GT(f->features.size(), 100u);
  for (const auto& x : f->features) EXPECT_LT(x.v, 600);
  // A mask of the wrong size is an error that says so.
  auto bad = Tracker::create(nc.camera, 0, cfg, cv::Mat(10, 10, CV_8UC1, cv::Scalar(255)));
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("size"), std::string::npos) << bad.message();
}

// tracker.mask_file is read as grey PNG or JPEG (common/image): the same valid
// mask as the same pixels handed over in memory; a file that is not an image
// is an error naming the key and the path.
TEST(Tracker, MaskFileGivesTheSameMaskAsTheImageInMemory) {
  const Camera cam(CameraModel(KannalaBrandt<double>(
                       (KannalaBrandt<double>::VecN() << 150, 150, 159.5, 119.5, -0.02, 0.005, 0, 0).finished())),
                   320, 240);
  cv::Mat body(cam.height(), cam.width(), CV_8UC1, cv::Scalar(255));
  body(cv::Rect(0, cam.height() / 2, cam.width(), cam.height() / 4)).setTo(0);
  const auto dir = std::filesystem::temp_directory_path() / ("omnislam-mask-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string png = (dir / "body.png").string(), txt = (dir / "body.txt").string();
  ASSERT_TRUE(cv::imwrite(png, body));
  std::ofstream(txt) << "no image";
  TrackerConfig cfg;
  auto in_memory = Tracker::create(cam, 0, cfg, body);
  ASSERT_TRUE(in_memory) << in_memory.message();
  cfg.mask_file = png;
  auto from_file = Tracker::create(cam, 0, cfg);
  ASSERT_TRUE(from_file) << from_file.message();
  EXPECT_EQ(cv::norm(from_file->valid_mask(), in_memory->valid_mask(), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(from_file->valid_mask()(cv::Rect(0, cam.height() / 2, cam.width(), cam.height() / 4))), 0);
  cfg.mask_file = txt;
  auto bad = Tracker::create(cam, 0, cfg);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("tracker.mask_file"), std::string::npos) << bad.message();
  EXPECT_NE(bad.message().find("body.txt"), std::string::npos) << bad.message();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace omnislam::tracking

namespace omnislam::tracking {
namespace {

// Descriptors against OpenCV's ORB on the whole image, for features described
// in the first frame (many: whole-image path) and in a later one (few: crops).
TEST(Tracker, OrbDescriptorsEqualOpenCvOrbOnTheWholeImage) {
  OMNISLAM_NEEDS_TEST_DATA();
  const auto nc = test::nuscenes("CAM_FRONT");
  TrackerConfig cfg;
  cfg.default_quota = 100000;
  auto t = Tracker::create(nc.camera, 0, cfg);
  ASSERT_TRUE(t) << t.message();
  const cv::Mat img = read_gray(nc.image);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const cv::Mat frames[2] = {img, test::rotate_view(img, nc.camera, R)};
  auto orb = cv::ORB::create(500, 1.2f, 1, cfg.orb_patch_size, 0, 2, cv::ORB::HARRIS_SCORE,
                             cfg.orb_patch_size, cfg.fast_threshold);
  for (int k = 0; k < 2; ++k) {
    auto f = t->process(frames[k], k);
    ASSERT_TRUE(f) << f.message();
    std::vector<cv::KeyPoint> kps;
    std::vector<const Feature*> fresh;
    for (const auto& x : f->features) {
      if (x.age != 0) continue;
      fresh.push_back(&x);
      kps.emplace_back(cv::Point2f(x.u, x.v), static_cast<float>(cfg.orb_patch_size));
      kps.back().class_id = static_cast<int>(fresh.size()) - 1;
    }
    ASSERT_GT(fresh.size(), k == 0 ? 300u : 3u) << "frame " << k;
    // Frame 1 must take the crop path: fewer than a quarter of the image in 79x79 crops.
    if (k == 1) {
      ASSERT_LT(fresh.size() * 79.0 * 79.0, 0.25 * img.total());
    }
    cv::Mat desc;
    orb->compute(frames[k], kps, desc);
    ASSERT_EQ(kps.size(), fresh.size());  // none so close to the border that ORB drops it
    for (std::size_t i = 0; i < kps.size(); ++i) {
      const Feature& x = *fresh[kps[i].class_id];
      ASSERT_TRUE(x.has_descriptor);
      EXPECT_TRUE(std::equal(x.descriptor.begin(), x.descriptor.end(), desc.ptr<std::uint8_t>(static_cast<int>(i))))
          << "frame " << k << " feature at " << x.u << "," << x.v;
    }
  }
}

}  // namespace
}  // namespace omnislam::tracking
