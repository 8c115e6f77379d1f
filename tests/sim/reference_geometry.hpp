// Independent geometry references for the simulator tests: signed distances
// to the world's primitives and a brute-force ray cast (every primitive,
// no grid, faces intersected one by one) — written apart from World's slab /
// DDA code so the tests compare two implementations.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "fusion/sim/world.hpp"

namespace omnislam::sim::testing {

/// Distance from p to the nearest surface (ground plane, box faces, cylinder walls/caps).
inline double distance_to_surfaces(const World& w, const Eigen::Vector3d& p) {
  double best = std::fabs(p.z());
  for (const Box& b : w.boxes()) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d l = R.transpose() * (p - b.center);
    const Eigen::Vector3d q = l.cwiseAbs() - b.half;
    const double outside = q.cwiseMax(0.0).norm();
    const double inside = std::min(q.maxCoeff(), 0.0);
    best = std::min(best, std::fabs(outside + inside));
  }
  for (const Cylinder& c : w.cylinders()) {
    const double r = std::hypot(p.x() - c.center.x(), p.y() - c.center.y());
    const double dr = r - c.radius, dz = std::max(c.z0 - p.z(), p.z() - c.z1);
    const double outside = std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
    const double inside = std::min(std::max(dr, dz), 0.0);
    best = std::min(best, std::fabs(outside + inside));
  }
  return best;
}

/// First intersection along a unit ray with any primitive (infinity if none).
inline double brute_force_range(const World& w, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  if (d.z() < 0 && o.z() > 0) best = -o.z() / d.z();
  for (const Box& b : w.boxes()) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(b.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Eigen::Vector3d ol = R.transpose() * (o - b.center), dl = R.transpose() * d;
    for (int a = 0; a < 3; ++a) {
      for (double side : {-1.0, 1.0}) {
        if (std::fabs(dl[a]) < 1e-15) continue;
        const double t = (side * b.half[a] - ol[a]) / dl[a];
        if (t <= 1e-9 || t >= best) continue;
        const Eigen::Vector3d q = ol + t * dl;
        bool inside = true;
        for (int k = 0; k < 3; ++k)
          if (k != a && std::fabs(q[k]) > b.half[k] + 1e-12) inside = false;
        if (inside) best = t;
      }
    }
  }
  for (const Cylinder& c : w.cylinders()) {
    // Wall: |(o + t d)_xy - c|^2 = r^2, smallest positive root with z inside.
    const Eigen::Vector2d oc(o.x() - c.center.x(), o.y() - c.center.y());
    const Eigen::Vector2d dxy(d.x(), d.y());
    const double A = dxy.squaredNorm(), B = 2 * oc.dot(dxy), C = oc.squaredNorm() - c.radius * c.radius;
    if (A > 1e-18 && B * B - 4 * A * C >= 0) {
      for (double sgn : {-1.0, 1.0}) {
        const double t = (-B + sgn * std::sqrt(B * B - 4 * A * C)) / (2 * A);
        const double z = o.z() + t * d.z();
        if (t > 1e-9 && t < best && z >= c.z0 && z <= c.z1) best = t;
      }
    }
    if (std::fabs(d.z()) > 1e-15) {
      const double t = (c.z1 - o.z()) / d.z();
      const Eigen::Vector3d q = o + t * d;
      if (t > 1e-9 && t < best && std::hypot(q.x() - c.center.x(), q.y() - c.center.y()) <= c.radius) best = t;
    }
  }
  return best;
}

}  // namespace omnislam::sim::testing
