// TrackerConfig validation/YAML and the quota selection.
#include <algorithm>
#include <fstream>
#include <sstream>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "fusion/tracking/select.hpp"
#include "fusion/tracking/tracker_config.hpp"

namespace omnislam::tracking {
namespace {

TEST(TrackerConfig, DefaultsAreValid) { EXPECT_TRUE(TrackerConfig{}.validate()); }

TEST(TrackerConfig, ValidateNamesTheBadKey) {
  auto expect_bad = [](auto mutate, const std::string& key) {
    TrackerConfig c;
    mutate(c);
    const Status s = c.validate();
    ASSERT_FALSE(s) << key;
    EXPECT_NE(s.message().find("tracker." + key + ":"), std::string::npos) << s.message();
  };
  expect_bad([](TrackerConfig& c) { c.klt_window_px = 20; }, "klt_window_px");
  expect_bad([](TrackerConfig& c) { c.cell_size_px = 0; }, "cell_size_px");
  expect_bad([](TrackerConfig& c) { c.max_per_cell = 0; }, "max_per_cell");
  expect_bad([](TrackerConfig& c) { c.fast_threshold = 300; }, "fast_threshold");
  expect_bad([](TrackerConfig& c) { c.border_margin_px = 10; }, "border_margin_px");
  expect_bad([](TrackerConfig& c) { c.pyramid_levels = -1; }, "pyramid_levels");
  expect_bad([](TrackerConfig& c) { c.ransac_threshold_rad = 0; }, "ransac_threshold_rad");
  expect_bad([](TrackerConfig& c) { c.ransac_confidence = 1.0; }, "ransac_confidence");
  expect_bad([](TrackerConfig& c) { c.ransac_min_points = 5; }, "ransac_min_points");
  expect_bad([](TrackerConfig& c) { c.default_quota = -3; }, "default_quota");
}

TEST(TrackerConfig, ReadsTheTrackerSectionOfYaml) {
  auto c = TrackerConfig::from_yaml(
      "transport: {backend: fastdds}\n"
      "tracker:\n  klt_window_px: 15\n  fast_threshold: 30\n  ransac_threshold_rad: 0.002\n"
      "  orb_enabled: false\n  default_quota: 123\n",
      "t.yaml");
  ASSERT_TRUE(c) << c.message();
  EXPECT_EQ(c->klt_window_px, 15);
  EXPECT_EQ(c->fast_threshold, 30);
  EXPECT_DOUBLE_EQ(c->ransac_threshold_rad, 0.002);
  EXPECT_FALSE(c->orb_enabled);
  EXPECT_EQ(c->default_quota, 123);
  EXPECT_EQ(c->max_per_cell, TrackerConfig{}.max_per_cell);  // untouched keys keep defaults
  auto none = TrackerConfig::from_yaml("other: 1\n", "n.yaml");
  ASSERT_TRUE(none) << none.message();

  auto unknown = TrackerConfig::from_yaml("tracker: {klt_windw_px: 15}\n", "t.yaml");
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.message().find("t.yaml: tracker.klt_windw_px: unknown key"), std::string::npos)
      << unknown.message();
  auto wrong_type = TrackerConfig::from_yaml("tracker: {klt_window_px: big}\n", "t.yaml");
  ASSERT_FALSE(wrong_type);
  EXPECT_NE(wrong_type.message().find("tracker.klt_window_px"), std::string::npos) << wrong_type.message();
  auto invalid = TrackerConfig::from_yaml("tracker: {klt_window_px: 16}\n", "t.yaml");
  ASSERT_FALSE(invalid);
  EXPECT_NE(invalid.message().find("t.yaml: tracker.klt_window_px"), std::string::npos) << invalid.message();
  EXPECT_FALSE(TrackerConfig::from_yaml_file("/nonexistent/t.yaml"));
}

TEST(TrackerConfig, DocsListEveryKey) {
  std::ifstream in(std::string(OMNISLAM_DOCS_DIR) + "/tracker.md");
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  ASSERT_GT(TrackerConfig::keys().size(), 20u);
  for (const auto& k : TrackerConfig::keys())
    EXPECT_NE(doc.find("| `" + k + "` |"), std::string::npos) << "docs/tracker.md lacks a row for " << k;
}

Feature feat(std::uint64_t id, float u, float v, float score) {
  Feature f;
  f.id = id;
  f.u = u;
  f.v = v;
  f.score = score;
  return f;
}

TEST(SelectSpread, KeepsEverythingUnderTheQuota) {
  std::vector<Feature> f = {feat(1, 10, 10, 5), feat(2, 20, 20, 1)};
  EXPECT_EQ(select_spread(f, 100, 100, 50, 5), (std::vector<int>{0, 1}));
  EXPECT_TRUE(select_spread(f, 100, 100, 50, 0).empty());
}

TEST(SelectSpread, EveryOccupiedCellBeforeASecondPickInAnyCell) {
  // 4x4 cells of 50 px; one crowded cell of strong corners and one weak
  // feature in each of 9 other cells.
  std::vector<Feature> f;
  std::uint64_t id = 0;
  for (int k = 0; k < 100; ++k) f.push_back(feat(id++, 10 + k % 10 * 3, 10 + k / 10 * 3, 100 + k));
  for (int c = 1; c <= 9; ++c) f.push_back(feat(id++, 25 + 50 * (c % 4), 25 + 50 * (c / 4), 1));
  const auto picked = select_spread(f, 200, 200, 50, 15);
  ASSERT_EQ(picked.size(), 15u);
  std::map<int, std::vector<float>> per_cell;
  for (int k : picked) per_cell[static_cast<int>(f[k].v) / 50 * 4 + static_cast<int>(f[k].u) / 50].push_back(f[k].score);
  EXPECT_EQ(per_cell.size(), 10u);       // all ten occupied cells
  EXPECT_EQ(per_cell[0].size(), 6u);     // the rest from the crowded cell...
  // ...and there the strongest six (scores 194..199).
  EXPECT_EQ(*std::min_element(per_cell[0].begin(), per_cell[0].end()), 194.0f);
}

TEST(SelectSpread, PartialRoundTakesTheBestScores) {
  std::vector<Feature> f;
  for (int c = 0; c < 4; ++c) f.push_back(feat(c, 25 + 50 * c, 25, static_cast<float>(c)));
  const auto picked = select_spread(f, 200, 50, 50, 2);
  EXPECT_EQ(picked, (std::vector<int>{2, 3}));
}

}  // namespace
}  // namespace omnislam::tracking
