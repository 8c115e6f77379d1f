#include "common/calib/calibrate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <Eigen/SVD>
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <fmt/format.h>

namespace omnislam::calib {

namespace {

using Pose = std::array<double, 6>;  // T_cam_board: angle-axis, then translation (m)
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// One corner's pixel error through model M with intrinsics k and pose.
template <class M>
struct CornerCost {
  Eigen::Vector2d uv;
  Eigen::Vector3d X_board;
  template <class T>
  bool operator()(const T* k, const T* pose, T* r) const {
    using MT = typename M::template Rebind<T>;
    typename MT::VecN kk;
    for (int i = 0; i < MT::kNumParams; ++i) kk[i] = k[i];
    if (MT::check_params(kk)) return false;
    const T X[3] = {T(X_board[0]), T(X_board[1]), T(X_board[2])};
    T p[3];
    ceres::AngleAxisRotatePoint(pose, X, p);
    const Eigen::Matrix<T, 3, 1> p_cam(p[0] + pose[3], p[1] + pose[4], p[2] + pose[5]);
    Eigen::Matrix<T, 2, 1> u;
    if (!MT(kk).project(p_cam, &u)) return false;
    r[0] = u[0] - T(uv[0]);
    r[1] = u[1] - T(uv[1]);
    return true;
  }
  static ceres::CostFunction* create(const Eigen::Vector2d& uv, const Eigen::Vector3d& X) {
    return new ceres::AutoDiffCostFunction<CornerCost, 2, M::kNumParams, 6>(
        new CornerCost{uv, X});
  }
};

template <class M>
Eigen::Vector3d to_cam(const Pose& pose, const Eigen::Vector3d& X) {
  double p[3];
  ceres::AngleAxisRotatePoint(pose.data(), X.data(), p);
  return {p[0] + pose[3], p[1] + pose[4], p[2] + pose[5]};
}

/// Squared pixel errors of a view; empty when a corner does not project.
template <class M>
std::vector<double> squared_errors(const M& m, const Pose& pose, const View& v,
                                   const std::vector<Eigen::Vector3d>& board) {
  std::vector<double> e2;
  for (size_t i = 0; i < board.size(); ++i) {
    Eigen::Vector2d uv;
    if (!m.project(to_cam<M>(pose, board[i]), &uv)) return {};
    e2.push_back((uv - v.corners_px[i]).squaredNorm());
  }
  return e2;
}

double rms_of(const std::vector<double>& e2) {
  if (e2.empty()) return kNaN;
  double s = 0;
  for (double x : e2) s += x;
  return std::sqrt(s / e2.size());
}

/// Board pose from bearings: DLT homography b ~ H (X, Y, 1), valid for any
/// direction (also beyond 90 deg), made a rotation by SVD.
template <class M>
std::optional<Pose> pose_from_bearings(const M& m, const View& v,
                                       const std::vector<Eigen::Vector3d>& board) {
  const size_t n = board.size();
  Eigen::MatrixXd A(2 * n, 9);
  std::vector<Eigen::Vector3d> b(n);
  for (size_t i = 0; i < n; ++i) {
    if (!m.unproject_bearing(v.corners_px[i], &b[i])) return std::nullopt;
    const Eigen::RowVector3d X(board[i][0], board[i][1], 1.0);
    A.row(2 * i) << Eigen::RowVector3d::Zero(), -b[i][2] * X, b[i][1] * X;
    A.row(2 * i + 1) << b[i][2] * X, Eigen::RowVector3d::Zero(), -b[i][0] * X;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d H;
  H << h.segment<3>(0).transpose(), h.segment<3>(3).transpose(), h.segment<3>(6).transpose();
  const double scale = 0.5 * (H.col(0).norm() + H.col(1).norm());
  if (!(scale > 0) || !std::isfinite(scale)) return std::nullopt;
  H /= scale;
  if (b[0].dot(H * Eigen::Vector3d(board[0][0], board[0][1], 1.0)) < 0) H = -H;
  Eigen::Matrix3d R;
  R << H.col(0), H.col(1), H.col(0).cross(H.col(1));
  Eigen::JacobiSVD<Eigen::Matrix3d> rs(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = rs.matrixU() * rs.matrixV().transpose();
  if (R.determinant() < 0) return std::nullopt;
  Pose pose;
  ceres::RotationMatrixToAngleAxis(R.data(), pose.data());  // column-major, as Eigen
  for (int i = 0; i < 3; ++i) pose[3 + i] = H(i, 2);
  return pose;
}

ceres::Solver::Options solver_options(int max_iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_SCHUR;
  o.max_num_iterations = max_iterations;
  o.function_tolerance = 1e-12;
  o.gradient_tolerance = 1e-12;
  o.parameter_tolerance = 1e-12;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  return o;
}

/// Refines one view's pose with the intrinsics fixed; plain least squares.
template <class M>
bool refine_pose(const M& m, const View& v, const std::vector<Eigen::Vector3d>& board,
                 Pose* pose, int max_iterations) {
  std::vector<double> k(m.params().data(), m.params().data() + M::kNumParams);
  ceres::Problem problem;
  for (size_t i = 0; i < board.size(); ++i)
    problem.AddResidualBlock(CornerCost<M>::create(v.corners_px[i], board[i]), nullptr, k.data(),
                             pose->data());
  problem.SetParameterBlockConstant(k.data());
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options(max_iterations), &problem, &summary);
  return summary.IsSolutionUsable();
}

/// Pose of a view through m: bearings homography, then refined on pixels.
template <class M>
std::optional<Pose> fit_view_pose(const M& m, const View& v,
                                  const std::vector<Eigen::Vector3d>& board, int max_iterations) {
  std::optional<Pose> pose = pose_from_bearings(m, v, board);
  if (!pose || squared_errors(m, *pose, v, board).empty()) return std::nullopt;
  if (!refine_pose(m, v, board, &*pose, max_iterations)) return std::nullopt;
  return pose;
}

double median_of(std::vector<double> x) {
  if (x.empty()) return kNaN;
  std::sort(x.begin(), x.end());
  const size_t n = x.size();
  return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/// The model's neutral shape with focal length f and centre (cx, cy).
std::vector<double> neutral_params(const std::string& model, double f, double cx, double cy) {
  if (model == "pinhole-radtan") return {f, f, cx, cy, 0, 0, 0, 0, 0};
  if (model == "kannala-brandt") return {f, f, cx, cy, 0, 0, 0, 0};
  if (model == "equisolid") return {f, cx, cy, 0, 0, 0, 0, 0, 0, 0};
  if (model == "eucm") return {f, f, cx, cy, 0.5, 1.0};
  if (model == "double-sphere") return {f, f, cx, cy, 0.0, 0.5};
  if (model == "mei") return {f, f, cx, cy, 1.0, 0, 0, 0, 0};
  return {};
}

/// Box constraints the models' check_params imply (open bounds made closed
/// with a small margin).
void set_bounds(const std::string& model, double* k, ceres::Problem* problem) {
  auto lo = [&](int i, double v) { problem->SetParameterLowerBound(k, i, v); };
  auto hi = [&](int i, double v) { problem->SetParameterUpperBound(k, i, v); };
  if (model == "equisolid") {
    lo(0, 1e-6);
    return;
  }
  lo(0, 1e-6);
  lo(1, 1e-6);
  if (model == "eucm") {
    lo(4, 0.0), hi(4, 1.0), lo(5, 1e-6);
  } else if (model == "double-sphere") {
    lo(4, -1 + 1e-6), hi(4, 1 - 1e-6), lo(5, 0.0), hi(5, 1.0);
  } else if (model == "mei") {
    lo(4, 0.0);
  }
}

template <class M>
Result<CalibrationResult> fit(const CalibrationInput& in, const FitOptions& opt, M model,
                              bool fixed) {
  constexpr int N = M::kNumParams;
  const std::string name = M::kName;
  const auto board = in.board.points_board();
  const size_t nv = in.views.size();
  auto say = [&](const std::string& s) {
    if (opt.progress) opt.progress(name + ": " + s);
  };

  if (!fixed) {
    // Focal length search with the neutral shape.
    const double cx = 0.5 * (in.width - 1), cy = 0.5 * (in.height - 1);
    std::vector<size_t> subset;
    const size_t step = std::max<size_t>(1, nv / 12);
    for (size_t i = 0; i < nv; i += step) subset.push_back(i);
    double best_score = std::numeric_limits<double>::infinity(), best_f = 0;
    const int steps = 40;
    for (int s = 0; s < steps; ++s) {
      const double f = in.width * 0.05 * std::pow(80.0, s / double(steps - 1));
      const std::vector<double> p = neutral_params(name, f, cx, cy);
      const M m(Eigen::Map<const typename M::VecN>(p.data()));
      std::vector<double> rms;
      for (size_t i : subset) {
        const auto pose = fit_view_pose(m, in.views[i], board, 15);
        const double r = pose ? rms_of(squared_errors(m, *pose, in.views[i], board)) : kNaN;
        rms.push_back(std::isfinite(r) ? r : std::numeric_limits<double>::infinity());
      }
      const double score = median_of(rms);
      if (score < best_score) best_score = score, best_f = f;
    }
    if (!std::isfinite(best_score))
      return fail(fmt::format("{}: initialisation failed: no focal length lets the model see the "
                              "boards (a model that cannot see beyond 90 deg on a fisheye?)",
                              name));
    const std::vector<double> p = neutral_params(name, best_f, cx, cy);
    model = M(Eigen::Map<const typename M::VecN>(p.data()));
    say(fmt::format("initial focal length {:.1f} px (median view RMS {:.2f} px with the neutral "
                    "shape)",
                    best_f, best_score));
  }

  std::vector<double> k(model.params().data(), model.params().data() + N);
  std::vector<Pose> poses(nv);
  std::vector<bool> active(nv, false), posed(nv, false);
  std::vector<std::vector<bool>> drop(nv, std::vector<bool>(board.size(), false));
  CalibrationResult res;
  res.views.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    res.views[i].name = in.views[i].name;
    res.views[i].corners = static_cast<int>(board.size());
    const auto pose = fit_view_pose(model, in.views[i], board, 50);
    if (pose) {
      poses[i] = *pose;
      active[i] = posed[i] = true;
    } else {
      res.views[i].outlier = true;
      res.views[i].reason = "no board pose through the initial model";
    }
  }

  ceres::Problem::Options popt;
  std::unique_ptr<ceres::Problem> problem;
  for (int round = 1; round <= 6; ++round) {
    int n_active = 0;
    for (size_t i = 0; i < nv; ++i) n_active += active[i];
    if (n_active < opt.min_views)
      return fail(fmt::format("{}: only {} usable views (of {}); at least {} needed", name,
                              n_active, nv, opt.min_views));
    problem = std::make_unique<ceres::Problem>(popt);
    problem->AddParameterBlock(k.data(), N);
    for (size_t i = 0; i < nv; ++i) {
      if (!active[i]) continue;
      for (size_t j = 0; j < board.size(); ++j) {
        if (drop[i][j]) continue;
        problem->AddResidualBlock(CornerCost<M>::create(in.views[i].corners_px[j], board[j]),
                                  fixed ? nullptr : new ceres::HuberLoss(opt.huber_px), k.data(),
                                  poses[i].data());
      }
    }
    if (fixed) problem->SetParameterBlockConstant(k.data());
    else set_bounds(name, k.data(), problem.get());
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options(opt.max_iterations), problem.get(), &summary);
    if (!summary.IsSolutionUsable())
      return fail(fmt::format("{}: the solver failed: {}", name, summary.message));
    model = M(Eigen::Map<const typename M::VecN>(k.data()));

    // Per-view RMS with the current intrinsics; poses refit for views out of the fit.
    std::vector<double> active_rms;
    for (size_t i = 0; i < nv; ++i) {
      if (!active[i]) {
        const auto pose = fit_view_pose(model, in.views[i], board, 50);
        posed[i] = pose.has_value();
        if (pose) poses[i] = *pose;
      }
      res.views[i].rms_px =
          posed[i] ? rms_of(squared_errors(model, poses[i], in.views[i], board)) : kNaN;
      if (active[i]) active_rms.push_back(res.views[i].rms_px);
    }
    const double med = median_of(active_rms);
    const double limit = std::max(opt.outlier_image_factor * med, opt.min_outlier_rms_px);
    int removed_views = 0, removed_corners = 0;
    for (size_t i = 0; i < nv; ++i) {
      if (!active[i]) continue;
      if (!(res.views[i].rms_px <= limit)) {
        active[i] = false;
        res.views[i].outlier = true;
        res.views[i].reason = fmt::format("RMS {:.2f} px > {:.2f} px ({} x the median {:.3f} px)",
                                          res.views[i].rms_px, limit, opt.outlier_image_factor,
                                          med);
        ++removed_views;
        continue;
      }
      const auto e2 = squared_errors(model, poses[i], in.views[i], board);
      for (size_t j = 0; j < board.size(); ++j)
        if (!drop[i][j] && std::sqrt(e2[j]) > opt.outlier_corner_px)
          drop[i][j] = true, ++removed_corners;
    }
    say(fmt::format("round {}: {} views, median view RMS {:.3f} px, {} iterations; removed {} "
                    "views, {} corners",
                    round, n_active, med, summary.iterations.size(), removed_views,
                    removed_corners));
    if (removed_views == 0 && removed_corners == 0) break;
  }

  // Overall RMS, corners, poses.
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < nv; ++i) {
    ViewResult& v = res.views[i];
    if (posed[i]) {
      Eigen::Matrix3d R;
      ceres::AngleAxisToRotationMatrix(poses[i].data(), R.data());
      v.T_cam_board.linear() = R;
      v.T_cam_board.translation() = Eigen::Vector3d(poses[i][3], poses[i][4], poses[i][5]);
    }
    if (!active[i]) continue;
    ++res.inlier_views;
    for (size_t j = 0; j < board.size(); ++j) v.corners_used += !drop[i][j];
    res.corners += v.corners_used;
    sum += v.rms_px * v.rms_px * v.corners;
    n += v.corners;
  }
  res.overall_rms_px = n ? std::sqrt(sum / n) : kNaN;
  for (int i = 0; i < N; ++i) res.param_names.push_back(M::kParamNames[i]);
  res.params = k;
  res.camera = Camera(CameraModel(model), in.width, in.height);

  if (!fixed) {
    // 1-sigma: covariance of the intrinsics block times the residual variance.
    res.sigma.assign(N, 0.0);
    ceres::Covariance::Options copt;
    copt.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance cov(copt);
    std::vector<std::pair<const double*, const double*>> blocks = {{k.data(), k.data()}};
    double cost = 0;
    problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    const int dof = 2 * res.corners - N - 6 * res.inlier_views;
    if (dof > 0 && cov.Compute(blocks, problem.get())) {
      Eigen::Matrix<double, N, N, Eigen::RowMajor> C;
      cov.GetCovarianceBlock(k.data(), k.data(), C.data());
      const double s2 = 2 * cost / dof;
      for (int i = 0; i < N; ++i) res.sigma[i] = std::sqrt(std::max(0.0, C(i, i) * s2));
    } else {
      res.covariance_note = "covariance not computable (rank-deficient: too few or too similar views)";
    }
  }
  return res;
}

}  // namespace

Status FitOptions::validate() const {
  const auto names = camera_model_names();
  if (std::find(names.begin(), names.end(), model) == names.end())
    return fail(fmt::format("model: unknown camera model '{}' (known: {})", model,
                            fmt::join(names, ", ")));
  if (!(huber_px > 0)) return fail(fmt::format("huber_px must be > 0, got {}", huber_px));
  if (!(outlier_image_factor > 1))
    return fail(fmt::format("outlier_image_factor must be > 1, got {}", outlier_image_factor));
  if (!(min_outlier_rms_px >= 0))
    return fail(fmt::format("min_outlier_rms_px must be >= 0, got {}", min_outlier_rms_px));
  if (!(outlier_corner_px > 0))
    return fail(fmt::format("outlier_corner_px must be > 0, got {}", outlier_corner_px));
  if (min_views < 3) return fail(fmt::format("min_views must be >= 3, got {}", min_views));
  if (max_iterations < 1)
    return fail(fmt::format("max_iterations must be >= 1, got {}", max_iterations));
  return ok_status();
}

namespace {
Status check_input(const CalibrationInput& in, const FitOptions& opt) {
  if (Status s = opt.validate(); !s) return s;
  if (Status s = in.board.validate(); !s) return s;
  if (in.width <= 0 || in.height <= 0)
    return fail(fmt::format("image size {}x{} is not usable", in.width, in.height));
  if (static_cast<int>(in.views.size()) < opt.min_views)
    return fail(fmt::format("too few views: the board was found in {} images; at least {} needed",
                            in.views.size(), opt.min_views));
  for (const View& v : in.views)
    if (static_cast<int>(v.corners_px.size()) != in.board.num_corners())
      return fail(fmt::format("{}: {} corners, the board has {}", v.name, v.corners_px.size(),
                              in.board.num_corners()));
  return ok_status();
}
}  // namespace

Result<CalibrationResult> calibrate(const CalibrationInput& input, const FitOptions& options) {
  if (Status s = check_input(input, options); !s) return s.error();
  const auto neutral = neutral_params(options.model, input.width, 0.5 * input.width,
                                      0.5 * input.height);
  auto model = make_camera_model(options.model, neutral);
  if (!model) return model.error();
  return model->visit([&](const auto& m) { return fit(input, options, m, false); });
}

Result<CalibrationResult> evaluate_camera(const CalibrationInput& input, const Camera& camera,
                                          const FitOptions& options) {
  FitOptions o = options;
  o.model = std::string(camera.model().name());
  if (Status s = check_input(input, o); !s) return s.error();
  if (camera.width() != input.width || camera.height() != input.height)
    return fail(fmt::format("camera is {}x{}, the images {}x{}", camera.width(), camera.height(),
                            input.width, input.height));
  return camera.model().visit([&](const auto& m) { return fit(input, o, m, true); });
}

double common_inlier_rms(const CalibrationResult& a, const CalibrationResult& b, int* views) {
  double sum = 0;
  size_t n = 0;
  int count = 0;
  for (size_t i = 0; i < a.views.size() && i < b.views.size(); ++i) {
    if (a.views[i].outlier || b.views[i].outlier) continue;
    ++count;
    sum += b.views[i].rms_px * b.views[i].rms_px * b.views[i].corners;
    n += b.views[i].corners;
  }
  if (views) *views = count;
  return n ? std::sqrt(sum / n) : kNaN;
}

}  // namespace omnislam::calib
