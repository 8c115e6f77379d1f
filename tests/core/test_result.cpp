#include <gtest/gtest.h>

#include "common/core/result.hpp"
#include "common/core/time.hpp"

using namespace omnislam;

namespace {
Result<int> parse_positive(int v) {
  if (v <= 0) return fail("value " + std::to_string(v) + " is not positive");
  return v;
}
}  // namespace

TEST(Result, CarriesValueOrError) {
  auto good = parse_positive(3);
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 3);
  auto bad = parse_positive(-2);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().message, "value -2 is not positive");
  bad.error().context("cfg.yaml: key 'n'");
  EXPECT_EQ(bad.message(), "cfg.yaml: key 'n': value -2 is not positive");
}

TEST(Result, StatusDefaultsToOk) {
  Status s;
  EXPECT_TRUE(s.ok());
  Status e = fail("boom");
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.message(), "boom");
}

TEST(Time, SecondsRoundTripToNanoseconds) {
  EXPECT_EQ(s_to_ns(1.5), 1'500'000'000);
  EXPECT_EQ(s_to_ns(-0.25), -250'000'000);
  EXPECT_DOUBLE_EQ(ns_to_s(2'000'000'001), 2.000000001);
}
