// Choosing at most Q features by score and spread: bucket them on a grid of
// square cells, then take round by round the best remaining feature of every
// cell (by score, ties: older first, then smaller id); within the last,
// partial round the best of those round's candidates win. No OpenCV.
#pragma once

#include <vector>

#include "fusion/tracking/features.hpp"

namespace omnislam::tracking {

/// Indices into `features` of the chosen ones, in ascending index order.
std::vector<int> select_spread(const std::vector<Feature>& features, int width, int height,
                               int cell_size_px, std::size_t quota);

}  // namespace omnislam::tracking
