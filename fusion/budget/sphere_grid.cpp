#include "fusion/budget/sphere_grid.hpp"

#include <algorithm>

namespace omnislam::budget {
namespace {

// atan2 to ~1e-5 rad (minimax polynomial on [0, 1], octant folding): cell
// boundaries need no more, and libm's atan2f was a tenth of a frame.
inline float fast_atan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = 3.14159274f - r;
  return y < 0 ? -r : r;
}

}  // namespace

SphereGrid::SphereGrid(int rows) : rows_(std::max(1, rows)) {
  row_start_.assign(rows_ + 1, 0);
  for (int r = 0; r < rows_; ++r) {
    const double z_centre = -1.0 + (r + 0.5) * 2.0 / rows_;
    const double cos_lat = std::sqrt(std::max(0.0, 1.0 - z_centre * z_centre));
    const int cols = std::max(1, static_cast<int>(std::lround(M_PI * rows_ * cos_lat)));
    row_start_[r + 1] = row_start_[r] + cols;
  }
}

int SphereGrid::cell(const Eigen::Vector3f& b) const {
  int row = static_cast<int>((b.z() + 1.0f) * 0.5f * static_cast<float>(rows_));
  row = std::clamp(row, 0, rows_ - 1);
  const int cols = row_start_[row + 1] - row_start_[row];
  if (cols == 1) return row_start_[row];
  const float lon = fast_atan2(b.y(), b.x());  // [-pi, pi]
  int col = static_cast<int>((lon + static_cast<float>(M_PI)) * (static_cast<float>(cols) / (2.0f * static_cast<float>(M_PI))));
  col = std::clamp(col, 0, cols - 1);
  return row_start_[row] + col;
}

BearingIndex::BearingIndex(double radius_rad) {
  const double chord = 2.0 * std::sin(std::min(radius_rad, M_PI) / 2.0);
  chord_ = static_cast<float>(chord * 1.001 + 1e-6);
  double side = std::max(chord, 2.0 / 64.0);
  n_ = std::max(1, static_cast<int>(std::floor(2.0 / side)));
  // n_ voxels of side 2 / n_ >= side >= chord.
  inv_side_ = static_cast<float>(n_ / 2.0);
  head_.assign(static_cast<std::size_t>(n_) * n_ * n_, -1);
}

void BearingIndex::clear() {
  for (int v : touched_) head_[v] = -1;
  touched_.clear();
  next_.clear();
  items_.clear();
}

void BearingIndex::insert(const Eigen::Vector3f& b, int item) {
  const int v = (coord(b.z()) * n_ + coord(b.y())) * n_ + coord(b.x());
  if (head_[v] < 0) touched_.push_back(v);
  next_.push_back(head_[v]);
  items_.push_back(item);
  head_[v] = static_cast<int>(items_.size()) - 1;
}

}  // namespace omnislam::budget
