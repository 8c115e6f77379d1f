// The model templates work with ceres::Jet: automatic derivatives agree with
// the analytic Jacobians (a second, independent check of them).
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "tests/camera/camera_test_util.hpp"

namespace omnislam {
namespace {

template <class M>
class JetTest : public ::testing::Test {};
TYPED_TEST_SUITE(JetTest, test::AllModels);

TYPED_TEST(JetTest, AutodiffMatchesAnalyticJacobians) {
  using M = TypeParam;
  constexpr int N = M::kNumParams;
  using JetP = ceres::Jet<double, 3>;
  using JetK = ceres::Jet<double, N>;
  const M m = M::make_default();
  const Eigen::Vector3d p(0.21, -0.13, 0.9);
  Eigen::Vector2d uv;
  typename M::Mat23 Jp;
  typename M::Mat2N Jk;
  ASSERT_TRUE(m.project(p, &uv, &Jp, &Jk));

  const auto mp = m.template cast<JetP>();
  Eigen::Matrix<JetP, 3, 1> pj;
  for (int i = 0; i < 3; ++i) pj[i] = JetP(p[i], i);
  Eigen::Matrix<JetP, 2, 1> uvj;
  ASSERT_TRUE(mp.project(pj, &uvj));
  for (int r = 0; r < 2; ++r) {
    EXPECT_NEAR(uvj[r].a, uv[r], 1e-12);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(uvj[r].v[c], Jp(r, c), 1e-9 * (1 + std::abs(Jp(r, c))));
  }

  typename decltype(m.template cast<JetK>())::VecN kj;
  for (int i = 0; i < N; ++i) kj[i] = JetK(m.params()[i], i);
  const typename M::template Rebind<JetK> mk(kj);
  Eigen::Matrix<JetK, 2, 1> uvk;
  ASSERT_TRUE(mk.project(p.cast<JetK>(), &uvk));
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < N; ++c)
      EXPECT_NEAR(uvk[r].v[c], Jk(r, c), 1e-9 * (1 + std::abs(Jk(r, c)))) << M::kParamNames[c];

  // Unprojection (iterative for some models) also runs on Jets.
  Eigen::Matrix<JetK, 3, 1> bj;
  ASSERT_TRUE(mk.unproject_bearing(uv.cast<JetK>(), &bj));
  EXPECT_NEAR(bj[0].a, p.normalized()[0], 1e-9);
}

}  // namespace
}  // namespace omnislam
