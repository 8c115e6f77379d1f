// docs/robustness.md's catalogue is checked, not just written: every row's
// first column names a test of this binary, and every test of this binary
// has a row (so the table neither promises an untested kind nor misses one).
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <set>
#include <string>

namespace {

std::set<std::string> catalogue_tests() {
  std::ifstream in(OMNISLAM_ROBUSTNESS_DOC);
  EXPECT_TRUE(in) << OMNISLAM_ROBUSTNESS_DOC;
  std::set<std::string> names;
  const std::regex row(R"(^\|\s*`([A-Za-z0-9_]+\.[A-Za-z0-9_]+)`\s*\|)");
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_search(line, m, row)) names.insert(m[1]);
  }
  return names;
}

std::set<std::string> registered_tests() {
  std::set<std::string> names;
  const auto* u = ::testing::UnitTest::GetInstance();
  for (int i = 0; i < u->total_test_suite_count(); ++i) {
    const auto* s = u->GetTestSuite(i);
    for (int j = 0; j < s->total_test_count(); ++j)
      names.insert(std::string(s->name()) + "." + s->GetTestInfo(j)->name());
  }
  return names;
}

}  // namespace

TEST(Catalogue, EveryKindHasATest) {
  const auto doc = catalogue_tests();
  const auto tests = registered_tests();
  EXPECT_GE(doc.size(), 20u) << "the catalogue table of " << OMNISLAM_ROBUSTNESS_DOC << " was not found";
  for (const auto& d : doc) EXPECT_TRUE(tests.count(d)) << "docs/robustness.md names `" << d << "`: no such test";
  for (const auto& t : tests) {
    if (t.rfind("Catalogue.", 0) == 0) continue;
    EXPECT_TRUE(doc.count(t)) << "test " << t << " has no row in docs/robustness.md";
  }
}
