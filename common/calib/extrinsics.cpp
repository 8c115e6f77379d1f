#include "common/calib/extrinsics.hpp"

#include <array>
#include <cmath>
#include <map>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

namespace omnislam::calib {

namespace {

using Pose = std::array<double, 6>;  // angle-axis, translation
constexpr double kMaxPairRmsFactor = 3.0;
constexpr double kMinPairRmsLimitPx = 1.0;

Pose to_pose(const Eigen::Isometry3d& T) {
  Pose p;
  const Eigen::Matrix3d R = T.linear();
  ceres::RotationMatrixToAngleAxis(R.data(), p.data());  // column-major, as Eigen
  for (int i = 0; i < 3; ++i) p[3 + i] = T.translation()[i];
  return p;
}

Eigen::Isometry3d to_iso(const Pose& p) {
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(p.data(), R.data());
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = Eigen::Vector3d(p[3], p[4], p[5]);
  return T;
}

/// A corner seen by camera j: board pose in camera i, then T_ci_cj^-1, then
/// model M with fixed intrinsics. With `chained` false, camera i itself.
template <class M>
struct PairCornerCost {
  Eigen::Vector2d uv;
  Eigen::Vector3d X_board;
  std::vector<double> k;
  bool chained;
  template <class T>
  bool operator()(const T* board_in_i, const T* T_ij, T* r) const {
    using MT = typename M::template Rebind<T>;
    typename MT::VecN kk;
    for (int i = 0; i < MT::kNumParams; ++i) kk[i] = T(k[i]);
    const T X[3] = {T(X_board[0]), T(X_board[1]), T(X_board[2])};
    T p_i[3];
    ceres::AngleAxisRotatePoint(board_in_i, X, p_i);
    for (int a = 0; a < 3; ++a) p_i[a] += board_in_i[3 + a];
    Eigen::Matrix<T, 3, 1> p;
    if (chained) {
      // p_j = R_ij^T (p_i - t_ij)
      const T d[3] = {p_i[0] - T_ij[3], p_i[1] - T_ij[4], p_i[2] - T_ij[5]};
      const T minus_w[3] = {-T_ij[0], -T_ij[1], -T_ij[2]};
      T p_j[3];
      ceres::AngleAxisRotatePoint(minus_w, d, p_j);
      p = Eigen::Matrix<T, 3, 1>(p_j[0], p_j[1], p_j[2]);
    } else {
      p = Eigen::Matrix<T, 3, 1>(p_i[0], p_i[1], p_i[2]);
    }
    Eigen::Matrix<T, 2, 1> u;
    if (!MT(kk).project(p, &u)) return false;
    r[0] = u[0] - T(uv[0]);
    r[1] = u[1] - T(uv[1]);
    return true;
  }
};

void add_view(const CameraCalibration& cam, int view, bool chained, double huber_px,
              double* board_in_i, double* T_ij, ceres::Problem* problem,
              std::vector<ceres::ResidualBlockId>* ids) {
  const auto X = cam.input->board.points_board();
  cam.result->camera.model().visit([&](const auto& m) {
    using M = std::decay_t<decltype(m)>;
    std::vector<double> k(m.params().data(), m.params().data() + M::kNumParams);
    for (size_t c = 0; c < X.size(); ++c) {
      auto* cost = new ceres::AutoDiffCostFunction<PairCornerCost<M>, 2, 6, 6>(
          new PairCornerCost<M>{cam.input->views[view].corners_px[c], X[c], k, chained});
      ids->push_back(problem->AddResidualBlock(cost, new ceres::HuberLoss(huber_px), board_in_i, T_ij));
    }
  });
}

}  // namespace

Result<ExtrinsicResult> calibrate_pair(const CameraCalibration& ci, const CameraCalibration& cj,
                                       double huber_px) {
  // Moments where both cameras have an inlier view.
  std::map<int, int> view_i;
  for (size_t v = 0; v < ci.input->views.size(); ++v)
    if (v < ci.moment.size() && ci.moment[v] >= 0 && !ci.result->views[v].outlier)
      view_i[ci.moment[v]] = static_cast<int>(v);
  std::vector<std::pair<int, int>> pairs;  // (view in i, view in j)
  for (size_t v = 0; v < cj.input->views.size(); ++v) {
    if (v >= cj.moment.size() || cj.moment[v] < 0 || cj.result->views[v].outlier) continue;
    const auto it = view_i.find(cj.moment[v]);
    if (it != view_i.end()) pairs.emplace_back(it->second, static_cast<int>(v));
  }
  if (pairs.empty())
    return fail("no synchronised moment where both cameras see the board (inlier views)");

  // Initial T_ij: quaternion mean of the per-moment estimates, mean translation.
  std::vector<Eigen::Isometry3d> est;
  for (const auto& [a, b] : pairs)
    est.push_back(ci.result->views[a].T_cam_board * cj.result->views[b].T_cam_board.inverse());
  Eigen::Vector4d qsum = Eigen::Vector4d::Zero();
  Eigen::Vector3d tsum = Eigen::Vector3d::Zero();
  const Eigen::Quaterniond q0(est[0].linear());
  for (const auto& T : est) {
    Eigen::Quaterniond q(T.linear());
    if (q.dot(q0) < 0) q.coeffs() = -q.coeffs();
    qsum += q.coeffs();
    tsum += T.translation();
  }
  Eigen::Isometry3d T_init = Eigen::Isometry3d::Identity();
  T_init.linear() = Eigen::Quaterniond(qsum.normalized()).toRotationMatrix();
  T_init.translation() = tsum / est.size();
  ExtrinsicResult res;
  for (const auto& T : est) {
    res.spread_deg = std::max(res.spread_deg, Eigen::AngleAxisd(T_init.linear().transpose() * T.linear()).angle() * 180 / M_PI);
    res.spread_m = std::max(res.spread_m, (T.translation() - T_init.translation()).norm());
  }

  Pose T_ij = to_pose(T_init);
  std::vector<Pose> boards;
  for (const auto& [a, b] : pairs) boards.push_back(to_pose(ci.result->views[a].T_cam_board));
  ceres::Problem problem;
  std::vector<ceres::ResidualBlockId> ids;
  for (size_t m = 0; m < pairs.size(); ++m) {
    add_view(ci, pairs[m].first, false, huber_px, boards[m].data(), T_ij.data(), &problem, &ids);
    add_view(cj, pairs[m].second, true, huber_px, boards[m].data(), T_ij.data(), &problem, &ids);
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_SCHUR;
  o.max_num_iterations = 200;
  o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 1e-12;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  if (!summary.IsSolutionUsable())
    return fail(fmt::format("extrinsics: the solver failed: {}", summary.message));
  double sum = 0;
  for (const auto id : ids) {
    double r[2];
    double cost;
    problem.EvaluateResidualBlock(id, false, &cost, r, nullptr);
    sum += r[0] * r[0] + r[1] * r[1];
  }
  res.T_cam_i_cam_j = to_iso(T_ij);
  res.moments = static_cast<int>(pairs.size());
  res.rms_px = std::sqrt(sum / ids.size());
  // One rigid T_ij must explain every moment: far above both cameras' own
  // RMS, the views are not synchronised (or a board's corners are ordered
  // differently in the two cameras); never a silently wrong pose.
  const double own = std::max(ci.result->overall_rms_px, cj.result->overall_rms_px);
  const double limit = std::max(kMaxPairRmsFactor * own, kMinPairRmsLimitPx);
  if (!(res.rms_px <= limit))
    return fail(fmt::format("extrinsics: no single T_cam_i_cam_j fits the {} moments: RMS {:.2f} px "
                            "> {:.2f} px (the cameras' own {:.3f} px; per-moment estimates spread "
                            "{:.1f} deg, {:.0f} mm): are the images synchronised, is the board "
                            "seen in both at once?",
                            res.moments, res.rms_px, limit, own, res.spread_deg,
                            res.spread_m * 1000));
  return res;
}

}  // namespace omnislam::calib
