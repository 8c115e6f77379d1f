#include "fusion/depth/angular_index.hpp"

#include <algorithm>
#include <cmath>

#include <flann/flann.hpp>

namespace omnislam::depth {
namespace {

constexpr double kMaxGridAngle = 175.0 * M_PI / 180.0;
constexpr int kMaxCellsPerSide = 512;

inline float chord2_limit(double radius_rad) {
  const double s = std::sin(0.5 * radius_rad);
  return static_cast<float>(4.0 * s * s);
}

class StereoGridIndex final : public AngularIndex {
 public:
  /// `reuse`: an index no longer needed; its buffers are taken (no fresh
  /// allocation and page faults per build).
  StereoGridIndex(const std::vector<Eigen::Vector3f>& bearings, double cell_rad, double max_angle_rad,
                  StereoGridIndex* reuse) {
    if (reuse) {
      cell_start_ = std::move(reuse->cell_start_);
      ids_ = std::move(reuse->ids_);
      sorted_ = std::move(reuse->sorted_);
    }
    const double max_angle = std::clamp(max_angle_rad, 1e-3, kMaxGridAngle);
    cos_max_ = static_cast<float>(std::cos(max_angle));
    s_max_ = std::tan(0.5 * max_angle);
    // Near the axis the stereographic plane has scale 1/2 (ds = dtheta / (1 + z)).
    h_ = std::max(0.5 * std::max(cell_rad, 1e-5), 2.0 * s_max_ / kMaxCellsPerSide);
    n_ = std::max(1, static_cast<int>(std::ceil(2.0 * s_max_ / h_)));
    inv_h_ = 1.0 / h_;
    const std::size_t num_cells = static_cast<std::size_t>(n_) * n_;
    // Counting sort by cell, in place: count into cell_start_[c], prefix
    // sums turn the counts into the cells' ends, then the points, taken
    // backwards, move each end down to the cell's start (points keep their
    // order within a cell; no second cell-sized array).
    thread_local std::vector<std::uint32_t> cell_of;  // scratch, reused between builds
    cell_of.assign(bearings.size(), UINT32_MAX);
    cell_start_.assign(num_cells + 1, 0);
    for (std::size_t i = 0; i < bearings.size(); ++i) {
      const Eigen::Vector3f& b = bearings[i];
      if (!(b.z() >= cos_max_)) continue;
      const int c = cell(b);
      cell_of[i] = static_cast<std::uint32_t>(c);
      ++cell_start_[c];
    }
    for (std::size_t c = 1; c < num_cells; ++c) cell_start_[c] += cell_start_[c - 1];
    const std::uint32_t total = cell_start_[num_cells - 1];
    cell_start_[num_cells] = total;
    ids_.resize(total);
    sorted_.resize(total);
    for (std::size_t i = bearings.size(); i-- > 0;) {
      if (cell_of[i] == UINT32_MAX) continue;
      const std::uint32_t k = --cell_start_[cell_of[i]];
      ids_[k] = static_cast<std::uint32_t>(i);
      sorted_[k] = bearings[i];
    }
  }

  void query(const Eigen::Vector3f& q, double radius_rad, std::vector<std::uint32_t>* out) const override {
    const double theta = std::acos(std::clamp(static_cast<double>(q.z()), -1.0, 1.0));
    const double rho_xy = std::hypot(static_cast<double>(q.x()), static_cast<double>(q.y()));
    double ux = 1.0, uy = 0.0;
    if (rho_xy > 1e-12) {
      ux = q.x() / rho_xy;
      uy = q.y() / rho_xy;
    }
    // The cone maps to a disc; its diameter lies along the meridian through q.
    const double a = theta - radius_rad;
    const double b = std::min(theta + radius_rad, M_PI - 1e-3);
    const double r1 = std::tan(0.5 * a);
    const double r2 = std::tan(0.5 * b);
    const double mid = 0.5 * (r1 + r2);
    const double rad = 0.5 * (r2 - r1) * 1.001 + 1e-6;
    const double cx = ux * mid, cy = uy * mid;
    const int x0 = clamp_cell(std::floor((cx - rad + s_max_) * inv_h_));
    const int x1 = clamp_cell(std::floor((cx + rad + s_max_) * inv_h_));
    const int y0 = clamp_cell(std::floor((cy - rad + s_max_) * inv_h_));
    const int y1 = clamp_cell(std::floor((cy + rad + s_max_) * inv_h_));
    const float limit = chord2_limit(radius_rad);
    for (int y = y0; y <= y1; ++y) {
      const std::size_t row = static_cast<std::size_t>(y) * n_;
      const std::uint32_t begin = cell_start_[row + x0];
      const std::uint32_t end = cell_start_[row + x1 + 1];  // cells of a row are contiguous
      for (std::uint32_t k = begin; k < end; ++k) {
        if ((sorted_[k] - q).squaredNorm() <= limit) out->push_back(ids_[k]);
      }
    }
  }

 private:
  int clamp_cell(double v) const { return std::clamp(static_cast<int>(v), 0, n_ - 1); }
  int cell(const Eigen::Vector3f& b) const {
    const double k = 1.0 / (1.0 + b.z());
    const int x = clamp_cell(std::floor((b.x() * k + s_max_) * inv_h_));
    const int y = clamp_cell(std::floor((b.y() * k + s_max_) * inv_h_));
    return y * n_ + x;
  }

  float cos_max_ = -1;
  double s_max_ = 1, h_ = 1, inv_h_ = 1;
  int n_ = 1;
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> ids_;
  std::vector<Eigen::Vector3f> sorted_;
};

class KdTreeIndex final : public AngularIndex {
 public:
  explicit KdTreeIndex(const std::vector<Eigen::Vector3f>& bearings) : data_(3 * bearings.size()) {
    for (std::size_t i = 0; i < bearings.size(); ++i)
      for (int k = 0; k < 3; ++k) data_[3 * i + k] = bearings[i][k];
    if (bearings.empty()) return;
    index_ = std::make_unique<flann::Index<flann::L2_Simple<float>>>(
        flann::Matrix<float>(data_.data(), bearings.size(), 3), flann::KDTreeSingleIndexParams(10));
    index_->buildIndex();
  }

  void query(const Eigen::Vector3f& q, double radius_rad, std::vector<std::uint32_t>* out) const override {
    if (!index_) return;
    float qv[3] = {q.x(), q.y(), q.z()};
    flann::Matrix<float> query(qv, 1, 3);
    std::vector<std::vector<std::size_t>> idx;
    std::vector<std::vector<float>> dist;
    flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0, false);
    index_->radiusSearch(query, idx, dist, chord2_limit(radius_rad), params);
    // Same acceptance test as the grid (FLANN's own distance is the same sum).
    const float limit = chord2_limit(radius_rad);
    for (std::size_t i : idx[0]) {
      const Eigen::Vector3f b(data_[3 * i], data_[3 * i + 1], data_[3 * i + 2]);
      if ((b - q).squaredNorm() <= limit) out->push_back(static_cast<std::uint32_t>(i));
    }
  }

 private:
  std::vector<float> data_;
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index_;
};

}  // namespace

std::unique_ptr<AngularIndex> make_grid_index(const std::vector<Eigen::Vector3f>& bearings,
                                              double cell_rad, double max_angle_rad,
                                              std::unique_ptr<AngularIndex> reuse) {
  return std::make_unique<StereoGridIndex>(bearings, cell_rad, max_angle_rad,
                                           dynamic_cast<StereoGridIndex*>(reuse.get()));
}

std::unique_ptr<AngularIndex> make_kdtree_index(const std::vector<Eigen::Vector3f>& bearings) {
  return std::make_unique<KdTreeIndex>(bearings);
}

}  // namespace omnislam::depth
