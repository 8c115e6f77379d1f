#include "fusion/tracking/select.hpp"

#include <algorithm>
#include <cmath>

namespace omnislam::tracking {

namespace {
bool better(const Feature& a, const Feature& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.age != b.age) return a.age > b.age;
  return a.id < b.id;
}
}  // namespace

std::vector<int> select_spread(const std::vector<Feature>& f, int width, int height,
                               int cell_size_px, std::size_t quota) {
  std::vector<int> out;
  if (f.size() <= quota) {
    for (std::size_t k = 0; k < f.size(); ++k) out.push_back(static_cast<int>(k));
    return out;
  }
  if (quota == 0) return out;
  const int cols = std::max(1, (width + cell_size_px - 1) / cell_size_px);
  const int rows = std::max(1, (height + cell_size_px - 1) / cell_size_px);
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(cols) * rows);
  for (std::size_t k = 0; k < f.size(); ++k) {
    const int cx = std::clamp(static_cast<int>(std::floor((f[k].u + 0.5f) / cell_size_px)), 0, cols - 1);
    const int cy = std::clamp(static_cast<int>(std::floor((f[k].v + 0.5f) / cell_size_px)), 0, rows - 1);
    cells[static_cast<std::size_t>(cy) * cols + cx].push_back(static_cast<int>(k));
  }
  for (auto& c : cells) std::sort(c.begin(), c.end(), [&](int a, int b) { return better(f[a], f[b]); });
  for (std::size_t round = 0; out.size() < quota; ++round) {
    std::vector<int> candidates;
    for (const auto& c : cells)
      if (round < c.size()) candidates.push_back(c[round]);
    if (candidates.empty()) break;
    const std::size_t room = quota - out.size();
    if (candidates.size() > room) {
      std::sort(candidates.begin(), candidates.end(), [&](int a, int b) { return better(f[a], f[b]); });
      candidates.resize(room);
    }
    out.insert(out.end(), candidates.begin(), candidates.end());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace omnislam::tracking
