#include "fusion/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "fusion/sim/procedural.hpp"

namespace omnislam::sim {
namespace {

constexpr double kEps = 1e-9;

// Deterministic random stream from a seed (counter-based, so the world does
// not depend on library implementations of distributions).
class Stream {
 public:
  explicit Stream(std::uint64_t seed) : seed_(seed) {}
  double uniform() { return to_unit(hash_keys(seed_, counter_++)); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  int index(int n) { return std::min(n - 1, static_cast<int>(uniform() * n)); }

 private:
  std::uint64_t seed_;
  std::uint64_t counter_ = 0;
};

struct Road {
  std::vector<Eigen::Vector2d> p;
  std::vector<Eigen::Vector2d> tangent;
};

Road make_road(const std::vector<Eigen::Vector2d>& xy) {
  Road r;
  if (xy.empty()) {
    for (double x = -60.0; x <= 60.0; x += 1.0) r.p.emplace_back(x, 0.0);
  } else {
    r.p = xy;
  }
  const int n = static_cast<int>(r.p.size());
  r.tangent.resize(n, Eigen::Vector2d::UnitX());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d d = r.p[std::min(i + 1, n - 1)] - r.p[std::max(i - 1, 0)];
    if (d.norm() > kEps) r.tangent[i] = d.normalized();
  }
  return r;
}

// Distance from road point q to a yaw-rotated rectangle (centre c, half sizes h).
double rect_distance(const Eigen::Vector2d& q, const Eigen::Vector2d& c, const Eigen::Vector2d& h,
                     double yaw) {
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const Eigen::Vector2d d = q - c;
  const Eigen::Vector2d l(cy * d.x() + sy * d.y(), -sy * d.x() + cy * d.y());
  const Eigen::Vector2d e((std::fabs(l.x()) - h.x()), (std::fabs(l.y()) - h.y()));
  return Eigen::Vector2d(std::max(e.x(), 0.0), std::max(e.y(), 0.0)).norm() +
         std::min(std::max(e.x(), e.y()), 0.0);
}

bool clear_of_road(const Road& road, const Eigen::Vector2d& c, const Eigen::Vector2d& h,
                   double yaw, double clearance) {
  const double reach = h.norm() + clearance;
  for (const auto& q : road.p) {
    if ((q - c).squaredNorm() > reach * reach) continue;
    if (rect_distance(q, c, h, yaw) < clearance) return false;
  }
  return true;
}

struct Footprint {
  Eigen::Vector2d c;
  double radius;
};

bool overlaps(const std::vector<Footprint>& taken, const Eigen::Vector2d& c, double radius) {
  for (const auto& f : taken) {
    if ((f.c - c).norm() < f.radius + radius) return true;
  }
  return false;
}

}  // namespace

Status WorldOptions::validate() const {
  if (!(road_half_width_m > 0.0 && std::isfinite(road_half_width_m))) {
    return fail(fmt::format("world.road_half_width_m: must be > 0, got {}", road_half_width_m));
  }
  const std::pair<const char*, double> densities[] = {{"building_density", building_density},
                                                      {"car_density", car_density},
                                                      {"pole_density", pole_density},
                                                      {"box_density", box_density}};
  for (const auto& [name, v] : densities) {
    if (!(v >= 0.0 && v <= 10.0)) {
      return fail(fmt::format("world.{}: must be in [0, 10], got {}", name, v));
    }
  }
  for (std::size_t i = 0; i < road_xy.size(); ++i) {
    if (!road_xy[i].allFinite()) return fail(fmt::format("world.road_xy[{}]: not finite", i));
  }
  return ok_status();
}

Result<World> World::generate(const WorldOptions& options) {
  if (auto s = options.validate(); !s) return s.error();
  const Road road = make_road(options.road_xy);
  Stream rng(hash_keys(options.seed, 0x776f726c64ULL));
  const double clear = options.road_half_width_m;

  // Road length decides how many objects line it.
  double length = 0.0;
  for (std::size_t i = 1; i < road.p.size(); ++i) length += (road.p[i] - road.p[i - 1]).norm();
  length = std::max(length, 50.0);
  const int n_road = static_cast<int>(road.p.size());

  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  std::vector<Footprint> taken;
  int next_id = 1;

  // A place beside the road: a road point, its side, an offset from the centre line.
  auto beside_road = [&](double offset, double along_jitter, Eigen::Vector2d* c, double* yaw) {
    const int i = rng.index(n_road);
    const Eigen::Vector2d t = road.tangent[i];
    const Eigen::Vector2d n(-t.y(), t.x());
    const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
    *c = road.p[i] + side * offset * n + rng.uniform(-along_jitter, along_jitter) * t;
    *yaw = std::atan2(t.y(), t.x());
  };

  // Buildings: façades parallel to the road, set back 2-20 m.
  const int n_buildings = static_cast<int>(options.building_density * length / 6.0);
  for (int k = 0; k < n_buildings * 6 && static_cast<int>(boxes.size()) < n_buildings; ++k) {
    const Eigen::Vector3d half(rng.uniform(5.0, 18.0), rng.uniform(4.0, 8.0),
                               rng.uniform(3.0, 12.0));
    Eigen::Vector2d c;
    double yaw;
    beside_road(clear + half.y() + rng.uniform(1.5, 12.0), 4.0, &c, &yaw);
    yaw += rng.uniform(-0.08, 0.08);
    const double radius = std::hypot(half.x(), half.y());
    if (!clear_of_road(road, c, half.head<2>(), yaw, clear + 1.0)) continue;
    if (overlaps(taken, c, radius * 0.7)) continue;
    taken.push_back({c, radius * 0.7});
    boxes.push_back({Eigen::Vector3d(c.x(), c.y(), half.z()), half, yaw, next_id++, 0,
                     rng.uniform(0.35, 0.75)});
  }

  auto add_car = [&](const Eigen::Vector2d& c, double yaw) {
    const Eigen::Vector3d body(rng.uniform(2.0, 2.5), rng.uniform(0.85, 1.0), 0.4);
    if (!clear_of_road(road, c, body.head<2>(), yaw, clear)) return;
    if (overlaps(taken, c, body.head<2>().norm())) return;
    taken.push_back({c, body.head<2>().norm()});
    const double albedo = rng.uniform(0.15, 0.85);
    const int id = next_id++;
    boxes.push_back({Eigen::Vector3d(c.x(), c.y(), 0.3 + body.z()), body, yaw, id, 1, albedo});
    const Eigen::Vector3d cabin(body.x() * 0.55, body.y() * 0.9, 0.32);
    const Eigen::Vector2d shift = rng.uniform(-0.3, 0.1) * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
    boxes.push_back({Eigen::Vector3d(c.x() + shift.x(), c.y() + shift.y(), 0.3 + 2 * body.z() + cabin.z()),
                     cabin, yaw, id, 1, albedo * 0.8});
  };
  // Parked cars along the road, and more scattered over the lot.
  const int n_cars = static_cast<int>(options.car_density * length / 7.0);
  for (int k = 0; k < n_cars; ++k) {
    Eigen::Vector2d c;
    double yaw;
    beside_road(clear + rng.uniform(1.2, 8.0), 3.0, &c, &yaw);
    if (rng.uniform() < 0.3) yaw += M_PI / 2;
    add_car(c, yaw + rng.uniform(-0.1, 0.1));
  }
  // Poles beside the road.
  const int n_poles = static_cast<int>(options.pole_density * length / 12.0);
  for (int k = 0; k < n_poles; ++k) {
    Eigen::Vector2d c;
    double yaw;
    beside_road(clear + rng.uniform(0.5, 4.0), 1.0, &c, &yaw);
    const double r = rng.uniform(0.08, 0.22);
    if (!clear_of_road(road, c, Eigen::Vector2d(r, r), 0.0, clear)) continue;
    if (overlaps(taken, c, r + 0.2)) continue;
    taken.push_back({c, r + 0.2});
    cylinders.push_back({c, r, 0.0, rng.uniform(3.0, 9.0), next_id++, rng.uniform(0.3, 0.8)});
  }
  // Crates, bins, barriers.
  const int n_crates = static_cast<int>(options.box_density * length / 8.0);
  for (int k = 0; k < n_crates; ++k) {
    Eigen::Vector2d c;
    double yaw;
    beside_road(clear + rng.uniform(0.5, 10.0), 3.0, &c, &yaw);
    const Eigen::Vector3d half(rng.uniform(0.25, 1.2), rng.uniform(0.25, 1.2),
                               rng.uniform(0.25, 1.1));
    yaw += rng.uniform(-M_PI, M_PI);
    if (!clear_of_road(road, c, half.head<2>(), yaw, clear)) continue;
    if (overlaps(taken, c, half.head<2>().norm())) continue;
    taken.push_back({c, half.head<2>().norm()});
    boxes.push_back({Eigen::Vector3d(c.x(), c.y(), half.z()), half, yaw, next_id++, 2,
                     rng.uniform(0.2, 0.8)});
  }
  return from_objects(std::move(boxes), std::move(cylinders), hash_keys(options.seed, 0x746578ULL));
}

World World::from_objects(std::vector<Box> boxes, std::vector<Cylinder> cylinders,
                          std::uint64_t texture_seed) {
  World w;
  w.boxes_ = std::move(boxes);
  w.cylinders_ = std::move(cylinders);
  w.texture_seed_ = texture_seed;
  w.build_grid();
  return w;
}

void World::build_grid() {
  double x0 = std::numeric_limits<double>::max(), y0 = x0, x1 = -x0, y1 = -x0;
  z_top_ = 0.0;
  box_cos_sin_.clear();
  for (const auto& b : boxes_) box_cos_sin_.emplace_back(std::cos(b.yaw), std::sin(b.yaw));
  std::vector<Eigen::Vector4d> aabb;  // xmin ymin xmax ymax per primitive, boxes then cylinders
  for (const auto& b : boxes_) {
    const double c = std::fabs(std::cos(b.yaw)), s = std::fabs(std::sin(b.yaw));
    const double ex = c * b.half.x() + s * b.half.y(), ey = s * b.half.x() + c * b.half.y();
    aabb.emplace_back(b.center.x() - ex, b.center.y() - ey, b.center.x() + ex, b.center.y() + ey);
    z_top_ = std::max(z_top_, b.center.z() + b.half.z());
  }
  for (const auto& c : cylinders_) {
    aabb.emplace_back(c.center.x() - c.radius, c.center.y() - c.radius, c.center.x() + c.radius,
                      c.center.y() + c.radius);
    z_top_ = std::max(z_top_, c.z1);
  }
  for (const auto& a : aabb) {
    x0 = std::min(x0, a[0]);
    y0 = std::min(y0, a[1]);
    x1 = std::max(x1, a[2]);
    y1 = std::max(y1, a[3]);
  }
  if (aabb.empty()) {
    nx_ = ny_ = 0;
    cell_start_.assign(1, 0);
    cell_refs_.clear();
    return;
  }
  cell_ = 4.0;
  grid_x0_ = x0 - 1e-6;
  grid_y0_ = y0 - 1e-6;
  nx_ = std::max(1, static_cast<int>(std::ceil((x1 - grid_x0_) / cell_ + 1e-9)));
  ny_ = std::max(1, static_cast<int>(std::ceil((y1 - grid_y0_) / cell_ + 1e-9)));
  std::vector<std::vector<int>> cells(static_cast<std::size_t>(nx_) * ny_);
  for (std::size_t k = 0; k < aabb.size(); ++k) {
    const int ref = k < boxes_.size() ? static_cast<int>(k)
                                      : -1 - static_cast<int>(k - boxes_.size());
    const int i0 = std::clamp(static_cast<int>((aabb[k][0] - grid_x0_) / cell_), 0, nx_ - 1);
    const int i1 = std::clamp(static_cast<int>((aabb[k][2] - grid_x0_) / cell_), 0, nx_ - 1);
    const int j0 = std::clamp(static_cast<int>((aabb[k][1] - grid_y0_) / cell_), 0, ny_ - 1);
    const int j1 = std::clamp(static_cast<int>((aabb[k][3] - grid_y0_) / cell_), 0, ny_ - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) cells[static_cast<std::size_t>(j) * nx_ + i].push_back(ref);
  }
  cell_start_.assign(cells.size() + 1, 0);
  cell_refs_.clear();
  for (std::size_t c = 0; c < cells.size(); ++c) {
    cell_start_[c] = static_cast<int>(cell_refs_.size());
    cell_refs_.insert(cell_refs_.end(), cells[c].begin(), cells[c].end());
  }
  cell_start_[cells.size()] = static_cast<int>(cell_refs_.size());
}

namespace {

// Ray vs yaw-rotated box (slab method in the box frame). face = 2*axis + (side > 0).
bool hit_box(const Box& b, const Eigen::Vector2d& cs, const Eigen::Vector3d& o,
             const Eigen::Vector3d& d, double t_max, double* t_out, int* face) {
  const double c = cs.x(), s = cs.y();
  const Eigen::Vector3d q = o - b.center;
  const double ol[3] = {c * q.x() + s * q.y(), -s * q.x() + c * q.y(), q.z()};
  const double dl[3] = {c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z()};
  double t_near = -std::numeric_limits<double>::infinity(), t_far = t_max;
  int axis = -1, side = 0;
  for (int a = 0; a < 3; ++a) {
    const double h = b.half[a];
    if (std::fabs(dl[a]) < 1e-15) {
      if (ol[a] < -h || ol[a] > h) return false;
      continue;
    }
    const double inv = 1.0 / dl[a];
    double t1 = (-h - ol[a]) * inv, t2 = (h - ol[a]) * inv;
    int s1 = -1;
    if (t1 > t2) {
      std::swap(t1, t2);
      s1 = 1;
    }
    if (t1 > t_near) {
      t_near = t1;
      axis = a;
      side = s1;
    }
    t_far = std::min(t_far, t2);
    if (t_near > t_far) return false;
  }
  if (axis < 0 || t_near <= kEps) return false;  // origin inside the box: no hit
  *t_out = t_near;
  *face = 2 * axis + (side > 0 ? 1 : 0);
  return true;
}

bool hit_cylinder(const Cylinder& cy, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                  double t_max, double* t_out, int* face) {
  const double ox = o.x() - cy.center.x(), oy = o.y() - cy.center.y();
  const double a = d.x() * d.x() + d.y() * d.y();
  double best = t_max;
  bool found = false;
  if (a > 1e-18) {
    const double b = ox * d.x() + oy * d.y();
    const double c = ox * ox + oy * oy - cy.radius * cy.radius;
    const double disc = b * b - a * c;
    if (disc >= 0.0 && c > 0.0) {  // outside the cylinder
      const double t = (-b - std::sqrt(disc)) / a;
      const double z = o.z() + t * d.z();
      if (t > kEps && t < best && z >= cy.z0 && z <= cy.z1) {
        best = t;
        *face = 0;
        found = true;
      }
    }
  }
  if (d.z() < 0.0 && o.z() > cy.z1) {  // top cap
    const double t = (cy.z1 - o.z()) / d.z();
    const double px = ox + t * d.x(), py = oy + t * d.y();
    if (t > kEps && t < best && px * px + py * py <= cy.radius * cy.radius) {
      best = t;
      *face = 1;
      found = true;
    }
  }
  if (found) *t_out = best;
  return found;
}

}  // namespace

bool World::trace_objects(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
                          double* t_hit, int* prim, int* face) const {
  if (nx_ == 0) return false;
  // Objects live in z in [0, z_top]: clip the ray to that slab.
  double t0 = 0.0, t1 = t_max;
  if (std::fabs(d.z()) > 1e-15) {
    double ta = (0.0 - o.z()) / d.z(), tb = (z_top_ - o.z()) / d.z();
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  } else if (o.z() < 0.0 || o.z() > z_top_) {
    return false;
  }
  // Clip to the grid rectangle.
  const double gx1 = grid_x0_ + nx_ * cell_, gy1 = grid_y0_ + ny_ * cell_;
  const double bmin[2] = {grid_x0_, grid_y0_}, bmax[2] = {gx1, gy1};
  for (int a = 0; a < 2; ++a) {
    if (std::fabs(d[a]) < 1e-15) {
      if (o[a] < bmin[a] || o[a] > bmax[a]) return false;
      continue;
    }
    double ta = (bmin[a] - o[a]) / d[a], tb = (bmax[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1) return false;

  // 2D DDA over the cells from t0 to t1.
  const double px = o.x() + t0 * d.x(), py = o.y() + t0 * d.y();
  int i = std::clamp(static_cast<int>((px - grid_x0_) / cell_), 0, nx_ - 1);
  int j = std::clamp(static_cast<int>((py - grid_y0_) / cell_), 0, ny_ - 1);
  const int step_i = d.x() > 0 ? 1 : -1, step_j = d.y() > 0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  const double dtx = std::fabs(d.x()) > 1e-15 ? cell_ / std::fabs(d.x()) : inf;
  const double dty = std::fabs(d.y()) > 1e-15 ? cell_ / std::fabs(d.y()) : inf;
  double tx = std::fabs(d.x()) > 1e-15
                  ? (grid_x0_ + (i + (step_i > 0 ? 1 : 0)) * cell_ - o.x()) / d.x()
                  : inf;
  double ty = std::fabs(d.y()) > 1e-15
                  ? (grid_y0_ + (j + (step_j > 0 ? 1 : 0)) * cell_ - o.y()) / d.y()
                  : inf;
  double best = t_max;
  bool found = false;
  while (true) {
    const std::size_t cidx = static_cast<std::size_t>(j) * nx_ + i;
    for (int r = cell_start_[cidx]; r < cell_start_[cidx + 1]; ++r) {
      const int ref = cell_refs_[r];
      double t;
      int f;
      const bool h = ref >= 0 ? hit_box(boxes_[ref], box_cos_sin_[ref], o, d, best, &t, &f)
                              : hit_cylinder(cylinders_[-1 - ref], o, d, best, &t, &f);
      if (h && t < best) {
        best = t;
        *prim = ref;
        *face = f;
        found = true;
      }
    }
    const double t_exit = std::min(tx, ty);
    if (found && best <= t_exit) break;
    if (t_exit > t1) break;
    if (tx < ty) {
      i += step_i;
      tx += dtx;
      if (i < 0 || i >= nx_) break;
    } else {
      j += step_j;
      ty += dty;
      if (j < 0 || j >= ny_) break;
    }
  }
  if (found) *t_hit = best;
  return found;
}

double World::sky_albedo(const Eigen::Vector3d& dir_world) {
  const double elev = std::asin(std::clamp(dir_world.z(), -1.0, 1.0));
  return 0.70 + 0.22 * std::sin(std::max(elev, 0.0));
}

double World::albedo(int object_id, int material, double base, double u, double v,
                     double fp) const {
  const std::uint64_t s = hash_keys(texture_seed_, static_cast<std::uint64_t>(object_id));
  double a = base;
  switch (material) {
    case -1:  // ground: asphalt / gravel with paint marks, stains, grit
      a += 0.20 * fbm(hash_keys(s, 1), u, v, 8.0, 9, fp);
      a += 0.25 * marks(hash_keys(s, 2), u, v, 0.9, 0.45, fp);
      a += 0.16 * marks(hash_keys(s, 3), u, v, 3.0, 0.35, fp);
      a += 0.22 * marks(hash_keys(s, 4), u, v, 0.25, 0.45, fp);
      a += 0.18 * marks(hash_keys(s, 5), u, v, 0.08, 0.40, fp);
      break;
    case 0:  // façade: panels, windows, posters, stains
      a += 0.18 * fbm(hash_keys(s, 1), u, v, 6.0, 9, fp);
      a += 0.30 * marks(hash_keys(s, 2), u, v, 1.8, 0.60, fp);
      a += 0.25 * marks(hash_keys(s, 3), u, v, 0.5, 0.50, fp);
      a += 0.20 * marks(hash_keys(s, 4), u, v, 0.12, 0.45, fp);
      break;
    case 1:  // car
      a += 0.12 * fbm(hash_keys(s, 1), u, v, 1.5, 8, fp);
      a += 0.25 * marks(hash_keys(s, 2), u, v, 0.5, 0.45, fp);
      a += 0.15 * marks(hash_keys(s, 3), u, v, 0.12, 0.35, fp);
      break;
    case 2:  // crate
      a += 0.18 * fbm(hash_keys(s, 1), u, v, 1.0, 8, fp);
      a += 0.25 * marks(hash_keys(s, 2), u, v, 0.25, 0.5, fp);
      break;
    default:  // pole
      a += 0.14 * fbm(hash_keys(s, 1), u, v, 1.0, 8, fp);
      a += 0.25 * marks(hash_keys(s, 2), u, v, 0.2, 0.4, fp);
      break;
  }
  return std::clamp(a, 0.03, 0.97);
}

bool World::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, Hit* hit,
                    double max_range, double pixel_angle_rad) const {
  double t_best = max_range;
  bool ground = false;
  if (d.z() < -1e-15 && o.z() > 0.0) {
    const double t = -o.z() / d.z();
    if (t <= t_best) {
      t_best = t;
      ground = true;
    }
  }
  double t_obj;
  int prim = 0, face = 0;
  const bool obj = trace_objects(o, d, t_best, &t_obj, &prim, &face) && t_obj <= t_best;
  if (!obj && !ground) {
    hit->range = std::numeric_limits<double>::infinity();
    hit->p_world = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    hit->normal_world = -d;
    hit->albedo = sky_albedo(d);
    hit->object_id = -1;
    hit->sky = true;
    return false;
  }
  hit->sky = false;
  const double t = obj ? t_obj : t_best;
  hit->range = t;
  hit->p_world = o + t * d;
  const Eigen::Vector3d& p = hit->p_world;
  double u = 0.0, v = 0.0, base = 0.3;
  int material = -1;
  if (!obj) {
    hit->normal_world = Eigen::Vector3d::UnitZ();
    hit->object_id = 0;
    u = p.x();
    v = p.y();
    base = 0.34;
  } else if (prim >= 0) {
    const Box& b = boxes_[prim];
    const double c = box_cos_sin_[prim].x(), s = box_cos_sin_[prim].y();
    const Eigen::Vector3d q = p - b.center;
    const double lx = c * q.x() + s * q.y(), ly = -s * q.x() + c * q.y();
    const int axis = face / 2;
    const double sign = (face % 2) ? 1.0 : -1.0;
    Eigen::Vector3d n_local = Eigen::Vector3d::Zero();
    n_local[axis] = sign;
    hit->normal_world = Eigen::Vector3d(c * n_local.x() - s * n_local.y(),
                                        s * n_local.x() + c * n_local.y(), n_local.z());
    if (axis == 0) {
      u = ly;
      v = p.z();
    } else if (axis == 1) {
      u = lx;
      v = p.z();
    } else {
      u = lx;
      v = ly;
    }
    u += 17.0 * face;  // different texture per face
    hit->object_id = b.object_id;
    material = b.material;
    base = b.base_albedo;
  } else {
    const Cylinder& cy = cylinders_[-1 - prim];
    const Eigen::Vector2d r(p.x() - cy.center.x(), p.y() - cy.center.y());
    if (face == 0) {
      hit->normal_world = Eigen::Vector3d(r.x(), r.y(), 0.0).normalized();
      u = std::atan2(r.y(), r.x()) * cy.radius;
      v = p.z();
    } else {
      hit->normal_world = Eigen::Vector3d::UnitZ();
      u = r.x() + 50.0;
      v = r.y();
    }
    hit->object_id = cy.object_id;
    material = 3;
    base = cy.base_albedo;
  }
  if (hit->normal_world.dot(d) > 0.0) hit->normal_world = -hit->normal_world;
  const double cos_inc = std::max(std::fabs(hit->normal_world.dot(d)), 0.15);
  const double fp = pixel_angle_rad > 0.0 ? t * pixel_angle_rad / cos_inc : 0.0;
  hit->albedo = albedo(hit->object_id, material, base, u, v, fp);
  return true;
}

}  // namespace omnislam::sim
