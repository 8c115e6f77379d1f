// KITTI raw drive folders (synced + rectified download):
//   <drive>/image_0<i>/timestamps.txt + data/<10 digits>.png   (i = 0..3)
//   <drive>/velodyne_points/timestamps_start.txt + data/<10 digits>.bin (float32 x y z reflectance)
//   calib_cam_to_cam.txt, calib_velo_to_cam.txt in <drive>/ or its parent (the date folder).
// The rig frame is the rectified cam0 frame: cameras are pinholes without
// distortion from P_rect_0<i> (S_rect_0<i> gives the size), the LiDAR pose is
// R_rect_00 * [R|T] of calib_velo_to_cam.txt. Scans are stamped with the
// sweep start (timestamps_start.txt); KITTI has no per-point time.
#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "common/camera/rig_io.hpp"
#include "common/dataset/files.hpp"
#include "common/dataset/item_reader.hpp"

namespace omnislam::dataset {
namespace fs = std::filesystem;

namespace {

using Calib = std::map<std::string, std::vector<double>>;

Result<Calib> read_calib(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return fail(path.string() + ": missing or unreadable");
  Calib c;
  std::string line;
  while (std::getline(in, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::stringstream ss(line.substr(colon + 1));
    std::vector<double> v;
    for (double x; ss >> x;) v.push_back(x);
    c[line.substr(0, colon)] = v;
  }
  return c;
}

Result<std::vector<double>> key(const Calib& c, const std::string& k, std::size_t n, const fs::path& file) {
  auto it = c.find(k);
  if (it == c.end()) return fail(file.string() + ": no " + k);
  if (it->second.size() != n) {
    return fail(file.string() + ": " + k + ": expected " + std::to_string(n) + " values, got " +
                std::to_string(it->second.size()));
  }
  return it->second;
}

// "2011-09-26 13:02:25.964389445" (UTC) -> ns since the epoch.
bool parse_kitti_time(const std::string& s, TimeNs& out) {
  std::tm tm{};
  int frac_digits = 0;
  long long frac = 0;
  const auto dot = s.find('.');
  if (std::sscanf(s.c_str(), "%d-%d-%d %d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday,
                  &tm.tm_hour, &tm.tm_min, &tm.tm_sec) != 6)
    return false;
  // Each field in its calendar range and the year in 1970..2261, so that the
  // stamp fits int64 ns (fuzzing: year 20000 overflowed the multiplication).
  if (tm.tm_year < 1970 || tm.tm_year > 2261 || tm.tm_mon < 1 || tm.tm_mon > 12 || tm.tm_mday < 1 ||
      tm.tm_mday > 31 || tm.tm_hour < 0 || tm.tm_hour > 23 || tm.tm_min < 0 || tm.tm_min > 59 ||
      tm.tm_sec < 0 || tm.tm_sec > 60)
    return false;
  if (dot != std::string::npos) {
    for (std::size_t i = dot + 1; i < s.size() && std::isdigit(static_cast<unsigned char>(s[i])) && frac_digits < 9; ++i) {
      frac = frac * 10 + (s[i] - '0');
      ++frac_digits;
    }
  }
  for (; frac_digits < 9; ++frac_digits) frac *= 10;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  out = static_cast<TimeNs>(timegm(&tm)) * 1'000'000'000 + frac;
  return true;
}

// [R|T] of a calib file (12 values) as a pose; `what` names it in errors.
Result<Eigen::Isometry3d> rigid(const Calib& c, const fs::path& file) {
  auto R = key(c, "R", 9, file);
  if (!R) return R.error();
  auto T = key(c, "T", 3, file);
  if (!T) return T.error();
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) M(r, k) = (*R)[3 * r + k];
    M(r, 3) = (*T)[r];
  }
  return make_pose(M, file.string() + ": [R|T]");
}

Result<Eigen::Isometry3d> rectification(const Calib& c, const fs::path& file) {
  auto R0 = key(c, "R_rect_00", 9, file);
  if (!R0) return R0.error();
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) M(r, k) = (*R0)[3 * r + k];
  return make_pose(M, file.string() + ": R_rect_00");
}

fs::path calib_file(const fs::path& drive, const std::string& name) {
  std::error_code ec;
  return fs::exists(drive / name, ec) ? drive / name : drive.parent_path() / name;
}

}  // namespace

Result<GroundTruth> read_kitti_oxts(const std::string& root) {
  const fs::path drive(root), oxts = drive / "oxts";
  const fs::path c2c = calib_file(drive, "calib_cam_to_cam.txt"), v2c = calib_file(drive, "calib_velo_to_cam.txt"),
                 i2v = calib_file(drive, "calib_imu_to_velo.txt");
  auto cc = read_calib(c2c);
  if (!cc) return cc.error();
  auto vc = read_calib(v2c);
  if (!vc) return vc.error();
  auto ic = read_calib(i2v);
  if (!ic) return ic.error();
  auto T_rect_cam = rectification(*cc, c2c);
  if (!T_rect_cam) return T_rect_cam.error();
  auto T_cam_velo = rigid(*vc, v2c);
  if (!T_cam_velo) return T_cam_velo.error();
  auto T_velo_imu = rigid(*ic, i2v);
  if (!T_velo_imu) return T_velo_imu.error();
  const Eigen::Isometry3d T_imu_rig = (*T_rect_cam * *T_cam_velo * *T_velo_imu).inverse();

  GroundTruth gt;
  gt.source = "KITTI oxts " + oxts.string() + " (rig = rectified cam0)";
  gt.world_frame = "the first oxts pose's IMU frame (x forward, y left, z up)";
  const fs::path ts = oxts / "timestamps.txt";
  std::ifstream in(ts);
  if (!in) return fail(ts.string() + ": missing or unreadable (a KITTI raw drive's oxts/ ground truth)");
  constexpr double kEarthRadiusM = 6378137.0, kDeg = M_PI / 180.0;
  std::optional<double> mercator_scale;
  std::optional<Eigen::Isometry3d> T_imu0_world;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = ts.string() + ":" + std::to_string(n);
    TimeNs t = 0;
    if (!parse_kitti_time(line, t)) {
      gt.warnings.push_back(where + ": cannot read a date-time 'YYYY-MM-DD HH:MM:SS.fffffffff'; pose skipped");
      continue;
    }
    if (!gt.poses.empty() && t <= gt.poses.back().stamp_ns) {
      gt.warnings.push_back(where + ": not after the previous stamp; pose skipped");
      continue;
    }
    char name[32];
    std::snprintf(name, sizeof name, "%010d.txt", n - 1);
    const fs::path file = oxts / "data" / name;
    std::ifstream f(file);
    std::vector<double> v;
    for (double x; v.size() < 6 && f >> x;) v.push_back(x);
    if (v.size() < 6 || !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }) ||
        std::abs(v[0]) >= 90.0) {
      gt.warnings.push_back(file.string() + (f.is_open() ? ": expected lat lon alt roll pitch yaw (finite, |lat| < 90)"
                                                          : ": missing or unreadable") + "; pose skipped");
      continue;
    }
    const double lat = v[0], lon = v[1], alt = v[2];
    if (!mercator_scale) mercator_scale = std::cos(lat * kDeg);
    Eigen::Isometry3d T_world_imu = Eigen::Isometry3d::Identity();
    T_world_imu.translation() = Eigen::Vector3d(*mercator_scale * kEarthRadiusM * lon * kDeg,
                                                *mercator_scale * kEarthRadiusM * std::log(std::tan((90.0 + lat) * kDeg / 2)),
                                                alt);
    T_world_imu.linear() = (Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(v[4], Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(v[3], Eigen::Vector3d::UnitX())).toRotationMatrix();
    if (!T_imu0_world) T_imu0_world = T_world_imu.inverse();
    gt.poses.push_back({t, *T_imu0_world * T_world_imu * T_imu_rig});
  }
  if (gt.poses.empty()) return fail(ts.string() + ": no readable oxts pose" +
                                    (gt.warnings.empty() ? std::string() : " (" + gt.warnings.front() + ")"));
  return gt;
}

Result<std::unique_ptr<DatasetReader>> open_kitti(const std::string& root, DatasetOptions options) {
  std::error_code ec;
  const fs::path drive(root);
  const fs::path c2c = calib_file(drive, "calib_cam_to_cam.txt"), v2c = calib_file(drive, "calib_velo_to_cam.txt");
  auto cc = read_calib(c2c);
  if (!cc) return cc.error();
  CalibrationEvent cal;
  cal.rig_name = drive.filename().string();
  cal.source = c2c.string();
  cal.rig_frame = "rectified cam0 (KITTI)";
  std::vector<int> cams;
  for (int i = 0; i < 4; ++i) {
    if (!fs::is_directory(drive / ("image_0" + std::to_string(i)), ec)) continue;
    const std::string s = "0" + std::to_string(i);
    auto P = key(*cc, "P_rect_" + s, 12, c2c);
    if (!P) return P.error();
    auto S = key(*cc, "S_rect_" + s, 2, c2c);
    if (!S) return S.error();
    const double fx = (*P)[0], fy = (*P)[5], cx = (*P)[2], cy = (*P)[6];
    auto m = make_camera_model("pinhole-radtan", {fx, fy, cx, cy, 0, 0, 0, 0});
    if (!m) return m.error().context(c2c.string() + ": P_rect_" + s);
    RigCamera rc;
    rc.name = "image_" + s;
    rc.camera = Camera(*m, static_cast<int>((*S)[0]), static_cast<int>((*S)[1]));
    // P = K [I | t]: t = K^-1 P[:,3] maps rectified cam0 points into cam i.
    const double tz = (*P)[11];
    const double tx = ((*P)[3] - cx * tz) / fx, ty = ((*P)[7] - cy * tz) / fy;
    rc.T_rig_cam = Eigen::Isometry3d::Identity();
    rc.T_rig_cam.translation() = -Eigen::Vector3d(tx, ty, tz);
    cal.rig.cameras.push_back(std::move(rc));
    cams.push_back(i);
  }
  if (cams.empty()) return fail(root + ": no image_0<i>/ folder");
  const bool has_velo = fs::is_directory(drive / "velodyne_points", ec);
  std::vector<std::string> warnings;
  if (has_velo) {
    // T_rig_lidar = R_rect_00 * [R|T] (rectified cam0 <- unrectified cam0 <- velodyne).
    auto vc = read_calib(v2c);
    auto T_cam_velo = vc ? rigid(*vc, v2c) : Result<Eigen::Isometry3d>(vc.error());
    auto T_rect_cam = rectification(*cc, c2c);
    if (T_cam_velo && T_rect_cam) {
      cal.rig.lidar = RigLidar{"velodyne", *T_rect_cam * *T_cam_velo};
      cal.lidar_source = v2c.string() + " (R_rect_00 * [R|T])";
    } else {
      warnings.push_back((T_cam_velo ? T_rect_cam.message() : T_cam_velo.message()) + "; the LiDAR pose is unknown");
    }
  }

  std::vector<detail::Item> items;
  auto list = [&](const fs::path& dir, const std::string& stamps_name, const std::string& ext,
                  int camera_index) {
    const fs::path ts = dir / stamps_name;
    std::ifstream in(ts);
    if (!in) {
      warnings.push_back(ts.string() + ": missing or unreadable; no data from " + dir.filename().string());
      return;
    }
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      TimeNs t = 0;
      const std::string where = ts.string() + ":" + std::to_string(n);
      if (!parse_kitti_time(line, t)) {
        warnings.push_back(where + ": cannot read a date-time 'YYYY-MM-DD HH:MM:SS.fffffffff'; line skipped");
        continue;
      }
      char name[32];
      std::snprintf(name, sizeof name, "%010d%s", n - 1, ext.c_str());
      items.push_back({t, camera_index, (dir / "data" / name).string(), where});
    }
  };
  for (std::size_t k = 0; k < cams.size(); ++k) {
    list(drive / ("image_0" + std::to_string(cams[k])), "timestamps.txt", ".png", static_cast<int>(k));
  }
  if (has_velo) {
    const bool start = fs::exists(drive / "velodyne_points" / "timestamps_start.txt", ec);
    if (!start) warnings.push_back((drive / "velodyne_points").string() +
                                   ": no timestamps_start.txt; scans are stamped with timestamps.txt");
    list(drive / "velodyne_points", start ? "timestamps_start.txt" : "timestamps.txt", ".bin", -1);
  }
  auto warn = [&](const std::string& w) { warnings.push_back(w); };
  items = detail::sort_items(std::move(items), warn);
  auto reader = std::make_unique<detail::ItemReader>(std::move(options), "KITTI raw drive " + root,
                                                     std::move(cal), std::move(items),
                                                     detail::ScanLayout{4, -1});
  for (const auto& w : warnings) reader->warn(w);
  return std::unique_ptr<DatasetReader>(std::move(reader));
}

}  // namespace omnislam::dataset
