// Forwarding header: the bearing RANSAC (essential matrix on unit bearings,
// 8-point, angular error) lives in common/geometry/bearing_ransac.hpp
// (namespace omnislam::geometry), shared with the estimator's two-view
// initialisation. The tracker and its tests keep these names.
#pragma once

#include "common/geometry/bearing_ransac.hpp"

namespace omnislam::tracking {

using geometry::BearingRansacOptions;
using geometry::BearingRansacResult;
using geometry::epipolar_angle;
using geometry::essential_from_bearings;
using geometry::ransac_essential;

}  // namespace omnislam::tracking
