#include "fusion/sim/dataset_writer.hpp"

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/camera/rig_io.hpp"

namespace omnislam::sim {
namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little,
              "the LiDAR .bin records are written as little-endian float32");

namespace {

// A YAML double-quoted scalar (backslash and quote escaped).
std::string quote(const std::string& text) {
  std::string q = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') q += '\\';
    if (c == '\n') {
      q += "\\n";
      continue;
    }
    q += c;
  }
  return q + "\"";
}

std::string num(double v) { return fmt::format("{:.17g}", v); }

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

std::string matrix_yaml(const Eigen::Isometry3d& T, const std::string& indent) {
  std::vector<double> d;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) d.push_back(T.matrix()(r, c));
  return fmt::format("{0}cols: 4\n{0}rows: 4\n{0}data: {1}\n", indent, list(d));
}

Status write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return fail(fmt::format("{}: cannot open file for writing", path.string()));
  out << text;
  if (!out) return fail(fmt::format("{}: write failed", path.string()));
  return ok_status();
}

Status make_dir(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) return fail(fmt::format("{}: cannot create folder: {}", p.string(), ec.message()));
  return ok_status();
}

// EuRoC sensor.yaml for a camera. Models EuRoC/Kalibr can express are written
// in their terms (camera_model pinhole + distortion_model radtan/equidistant);
// every file also carries our exact model and parameters.
std::string camera_sensor_yaml(const RigCamera& rc, int index, double rate_hz) {
  const Camera& c = rc.camera;
  const std::vector<double> p = c.model().params_vector();
  const std::string model(c.model().name());
  std::string s = "%YAML:1.0\n";
  s += "sensor_type: camera\n";
  s += fmt::format("comment: {}\n", quote(fmt::format("cam{} '{}' of omnislam-simulate", index, rc.name)));
  s += "T_BS:\n" + matrix_yaml(rc.T_rig_cam, "  ");
  s += fmt::format("rate_hz: {}\n", num(rate_hz));
  s += fmt::format("resolution: [{}, {}]\n", c.width(), c.height());
  if (model == "pinhole-radtan" && p[8] == 0.0) {
    s += fmt::format("camera_model: pinhole\nintrinsics: {}\n", list({p[0], p[1], p[2], p[3]}));
    s += fmt::format("distortion_model: radtan\ndistortion_coefficients: {}\n",
                     list({p[4], p[5], p[6], p[7]}));
  } else if (model == "kannala-brandt") {
    s += fmt::format("camera_model: pinhole\nintrinsics: {}\n", list({p[0], p[1], p[2], p[3]}));
    s += fmt::format("distortion_model: equidistant\ndistortion_coefficients: {}\n",
                     list({p[4], p[5], p[6], p[7]}));
  } else {
    s += fmt::format("camera_model: {}\nintrinsics: {}\n", model, list(p));
    s += "distortion_model: none\ndistortion_coefficients: []\n";
  }
  s += fmt::format("omnislam_model: {}\nomnislam_params: {}\n", model, list(p));
  const ValidArea& a = c.valid_area();
  if (a.max_angle_rad < M_PI) s += fmt::format("max_angle_deg: {}\n", num(a.max_angle_rad * 180 / M_PI));
  if (a.has_circle()) {
    s += fmt::format("valid_circle: {}\n", list({a.circle_cx, a.circle_cy, a.circle_radius}));
  }
  return s;
}

std::string lidar_sensor_yaml(const RigLidar& l, const LidarModel& m) {
  std::vector<double> el;
  for (double e : m.elevations()) el.push_back(e * 180.0 / M_PI);
  std::string s = "%YAML:1.0\n";
  s += "sensor_type: lidar\n";
  s += fmt::format("comment: {}\n",
                   quote(fmt::format("'{}' of omnislam-simulate, spinning counter-clockwise from +x", l.name)));
  s += "T_BS:\n" + matrix_yaml(l.T_rig_lidar, "  ");
  s += fmt::format("rate_hz: {}\n", num(m.rate_hz));
  s += fmt::format("beams: {}\n", m.beams);
  s += fmt::format("elevations_deg: {}\n", list(el));
  s += fmt::format("azimuth_steps: {}\n", m.azimuth_steps);
  s += fmt::format("range_noise_m: {}\n", num(m.range_noise_m));
  s += fmt::format("dropout_prob: {}\n", num(m.dropout_prob));
  s += fmt::format("min_range_m: {}\nmax_range_m: {}\n", num(m.min_range_m), num(m.max_range_m));
  s += fmt::format("instantaneous: {}\n", m.instantaneous ? "true" : "false");
  s += "record: \"float32 little-endian x y z intensity time (20 bytes); x y z in m, LiDAR frame at "
       "the point's time; intensity 0..255; time in s since the file's stamp (sweep start)\"\n";
  return s;
}

std::string simulation_yaml(const Sequence& seq, const DatasetWriteOptions& w) {
  const SequenceOptions& o = seq.options();
  std::string s;
  s += fmt::format("omnislam_simulation_version: {}\n", kDatasetVersion);
  for (const auto& [k, v] : w.provenance) s += fmt::format("{}: {}\n", k, quote(v));
  s += fmt::format("rig: {}\n", quote(o.rig.name));
  s += fmt::format("seed: {}\n", o.seed);
  s += "trajectory:\n";
  s += fmt::format("  kind: {}\n", seq.trajectory().kind());
  s += fmt::format("  length_m: {}\n", num(seq.trajectory().length_m()));
  s += fmt::format("  mean_speed_mps: {}\n", num(o.speed_mps));
  s += fmt::format("  start_ns: {}\n", o.trajectory_options.start_ns);
  s += fmt::format("  height_m: {}\n", num(o.trajectory_options.height_m));
  s += fmt::format("  wobble_deg: {}\n", num(o.trajectory_options.wobble_deg));
  s += fmt::format("duration_s: {}\n", num(o.duration_s));
  s += fmt::format("camera_rate_hz: {}\n", num(o.camera_rate_hz));
  s += fmt::format("lidar_rate_hz: {}\n", num(o.lidar_rate_hz));
  s += fmt::format("lidar_offset_ns: {}\n", o.lidar_offset_ns);
  // Real-sensor effects: written only when on (the file of a sequence
  // without them is unchanged).
  if (o.lidar_clock_offset_ns != 0) s += fmt::format("lidar_clock_offset_ns: {}\n", o.lidar_clock_offset_ns);
  if (o.exposure_steps.enabled()) {
    s += "exposure_steps:\n";
    s += fmt::format("  mean_interval_s: {}\n  min_gain: {}\n  max_gain: {}\n  min_change: {}\n",
                     num(o.exposure_steps.mean_interval_s), num(o.exposure_steps.min_gain),
                     num(o.exposure_steps.max_gain), num(o.exposure_steps.min_change));
  }
  if (o.calibration_error.enabled()) {
    const CalibrationError& e = o.calibration_error;
    s += "calibration_error:\n";
    s += fmt::format("  camera_rotation_deg: {}\n  camera_translation_m: {}\n", num(e.camera_rotation_deg),
                     num(e.camera_translation_m));
    s += fmt::format("  lidar_rotation_deg: {}\n  lidar_translation_m: {}\n", num(e.lidar_rotation_deg),
                     num(e.lidar_translation_m));
  }
  s += fmt::format("frames: {}\nscans: {}\n", seq.frame_count(), seq.scan_count());
  s += "render:\n";
  s += fmt::format("  noise_sigma: {}\n", num(o.render.noise_sigma));
  s += fmt::format("  vignetting: {}\n", o.render.vignetting ? "true" : "false");
  s += fmt::format("  vignetting_strength: {}\n", num(o.render.vignetting_strength));
  s += fmt::format("  exposure: {}\n", num(o.render.exposure));
  s += fmt::format("  max_range_m: {}\n", num(o.render.max_range_m));
  s += "world:\n";
  s += fmt::format("  road_half_width_m: {}\n", num(o.world.road_half_width_m));
  s += fmt::format("  building_density: {}\n  car_density: {}\n  pole_density: {}\n  box_density: {}\n",
                   num(o.world.building_density), num(o.world.car_density),
                   num(o.world.pole_density), num(o.world.box_density));
  s += fmt::format("  boxes: {}\n  cylinders: {}\n", seq.world().boxes().size(),
                   seq.world().cylinders().size());
  if (seq.rig().rig.lidar) {
    const LidarModel& m = seq.options().rig.lidar;
    s += "lidar:\n";
    s += fmt::format("  beams: {}\n  azimuth_steps: {}\n  range_noise_m: {}\n  dropout_prob: {}\n",
                     m.beams, m.azimuth_steps, num(m.range_noise_m), num(m.dropout_prob));
    s += fmt::format("  min_elevation_deg: {}\n  max_elevation_deg: {}\n", num(m.elevations().front() * 180 / M_PI),
                     num(m.elevations().back() * 180 / M_PI));
    s += fmt::format("  max_range_m: {}\n  instantaneous: {}\n", num(m.max_range_m),
                     m.instantaneous ? "true" : "false");
  }
  s += fmt::format("depth_maps: {}\n", w.depth_maps ? "true" : "false");
  s += fmt::format("lidar_exact: {}\n", w.lidar_exact ? "true" : "false");
  return s;
}

// "ns,p,q,v,b_w,b_a" EuRoC ground-truth row.
std::string euroc_row(TimeNs t, const Eigen::Isometry3d& T, const Eigen::Vector3d& v) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d p = T.translation();
  return fmt::format("{},{:.9f},{:.9f},{:.9f},{:.12f},{:.12f},{:.12f},{:.12f},{:.9f},{:.9f},{:.9f},0,0,0,0,0,0\n",
                     t, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), v.x(), v.y(), v.z());
}

std::string tum_row(TimeNs t, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d p = T.translation();
  // Seconds with 9 decimals from the integer ns (no double rounding of the epoch).
  const TimeNs sec = t / 1'000'000'000, frac = t % 1'000'000'000;
  return fmt::format("{}.{:09d} {:.9f} {:.9f} {:.9f} {:.12f} {:.12f} {:.12f} {:.12f}\n", sec, frac,
                     p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
}

class CsvAppender {
 public:
  Status open(const fs::path& path, const std::string& header) {
    path_ = path;
    out_.open(path, std::ios::binary | std::ios::trunc);
    if (!out_) return fail(fmt::format("{}: cannot open file for writing", path.string()));
    return line(header);
  }
  Status line(const std::string& text) {
    out_ << text;
    out_.flush();
    if (!out_) return fail(fmt::format("{}: write failed", path_.string()));
    return ok_status();
  }

 private:
  fs::path path_;
  std::ofstream out_;
};

Status write_scan(const LidarScan& scan, const fs::path& path) {
  std::vector<float> rec;
  rec.reserve(scan.size() * 5);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    rec.insert(rec.end(), {scan.p_lidar[i].x(), scan.p_lidar[i].y(), scan.p_lidar[i].z(),
                           scan.intensity[i], scan.time_s[i]});
  }
  std::ofstream bin(path, std::ios::binary);
  bin.write(reinterpret_cast<const char*>(rec.data()),
            static_cast<std::streamsize>(rec.size() * sizeof(float)));
  if (!bin) return fail(fmt::format("{}: write failed", path.string()));
  return ok_status();
}

}  // namespace

Status write_png(const GrayImage& image, const std::string& path) {
  const cv::Mat m(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
  try {
    if (!cv::imwrite(path, m, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
      return fail(fmt::format("{}: cannot write PNG", path));
    }
  } catch (const cv::Exception& e) {
    return fail(fmt::format("{}: cannot write PNG: {}", path, e.what()));
  }
  return ok_status();
}

Status write_contact_sheet(const std::vector<GrayImage>& images, const std::string& path,
                           int tile_width, int per_row) {
  if (images.empty()) return fail(fmt::format("{}: no images for the contact sheet", path));
  std::vector<cv::Mat> tiles;
  int tile_h = 0;
  for (const auto& img : images) {
    const cv::Mat m(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()));
    cv::Mat t;
    const int h = std::max(1, static_cast<int>(std::lround(double(img.height) * tile_width / img.width)));
    cv::resize(m, t, cv::Size(tile_width, h), 0, 0, cv::INTER_AREA);
    tile_h = std::max(tile_h, h);
    tiles.push_back(t);
  }
  const int gap = 4;
  const int cols = std::min<int>(per_row, static_cast<int>(tiles.size()));
  const int rows = (static_cast<int>(tiles.size()) + cols - 1) / cols;
  cv::Mat sheet(rows * tile_h + (rows + 1) * gap, cols * tile_width + (cols + 1) * gap, CV_8UC1,
                cv::Scalar(128));
  for (std::size_t i = 0; i < tiles.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    tiles[i].copyTo(sheet(cv::Rect(gap + c * (tile_width + gap), gap + r * (tile_h + gap),
                                   tiles[i].cols, tiles[i].rows)));
  }
  try {
    if (!cv::imwrite(path, sheet, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      return fail(fmt::format("{}: cannot write PNG", path));
    }
  } catch (const cv::Exception& e) {
    return fail(fmt::format("{}: cannot write PNG: {}", path, e.what()));
  }
  return ok_status();
}

Status write_range_png_mm(const FloatImage& range, const std::string& path) {
  cv::Mat m(range.height, range.width, CV_16UC1);
  for (int v = 0; v < range.height; ++v) {
    for (int u = 0; u < range.width; ++u) {
      const float r = range.at(u, v);
      const double mm = std::isfinite(r) ? std::round(r * 1000.0) : 0.0;
      m.at<std::uint16_t>(v, u) = mm >= 1.0 && mm <= 65534.0 ? static_cast<std::uint16_t>(mm) : 0;
    }
  }
  try {
    if (!cv::imwrite(path, m)) return fail(fmt::format("{}: cannot write PNG", path));
  } catch (const cv::Exception& e) {
    return fail(fmt::format("{}: cannot write PNG: {}", path, e.what()));
  }
  return ok_status();
}

Status write_dataset(const Sequence& seq, const std::string& out_dir,
                     const DatasetWriteOptions& w) {
  if (!(w.gt_rate_hz > 0.0 && w.gt_rate_hz <= 10000.0)) {
    return fail(fmt::format("dataset.gt_rate_hz: must be in (0, 10000], got {}", w.gt_rate_hz));
  }
  const fs::path out(out_dir);
  const fs::path mav0 = out / "mav0";
  if (auto s = make_dir(mav0); !s) return s;
  // What the pipeline reads is the calibration (perturbed with
  // calibration_error); rig_true.yaml holds the truth the images follow.
  const Rig& rig = seq.calibration_rig();
  const SequenceOptions& o = seq.options();

  if (auto s = write_rig_yaml(rig, (out / "rig.yaml").string()); !s) return s;
  if (auto s = write_rig_yaml(seq.rig().rig, (out / "rig_true.yaml").string()); !s) return s;
  std::string camchain_note = "written";
  if (!rig.cameras.empty()) {
    auto camchain = format_kalibr_camchain(rig);
    if (camchain) {
      if (auto s = write_text(out / "camchain.yaml", *camchain); !s) return s;
    } else {
      camchain_note = "not written: " + camchain.message();
    }
  }
  DatasetWriteOptions wp = w;
  wp.provenance.emplace_back("camchain", camchain_note);
  if (auto s = write_text(out / "simulation.yaml", simulation_yaml(seq, wp)); !s) return s;

  // Ground truth of the rig (EuRoC + TUM) over the whole sequence.
  {
    const fs::path gt_dir = mav0 / "state_groundtruth_estimate0";
    if (auto s = make_dir(gt_dir); !s) return s;
    std::string euroc =
        "#timestamp,p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],"
        "q_RS_z [],v_RS_R_x [m s^-1],v_RS_R_y [m s^-1],v_RS_R_z [m s^-1],b_w_RS_S_x [rad s^-1],"
        "b_w_RS_S_y [rad s^-1],b_w_RS_S_z [rad s^-1],b_a_RS_S_x [m s^-2],b_a_RS_S_y [m s^-2],"
        "b_a_RS_S_z [m s^-2]\n";
    std::string tum = "# T_world_rig of omnislam-simulate: t[s] tx ty tz qx qy qz qw\n";
    const TimeNs t0 = seq.trajectory().start_ns();
    const TimeNs t_end = t0 + static_cast<TimeNs>(std::llround(o.duration_s * 1e9));
    for (std::int64_t k = 0;; ++k) {
      const TimeNs t = t0 + static_cast<TimeNs>(std::llround(k * 1e9 / w.gt_rate_hz));
      if (t > t_end) break;
      const Eigen::Isometry3d T = seq.trajectory().T_world_rig(t);
      euroc += euroc_row(t, T, seq.trajectory().velocity_world(t));
      tum += tum_row(t, T);
    }
    if (auto s = write_text(gt_dir / "data.csv", euroc); !s) return s;
    if (auto s = write_text(out / "groundtruth_tum.txt", tum); !s) return s;
  }

  // Per-sensor folders and incremental data.csv files.
  std::vector<CsvAppender> cam_csv(rig.cameras.size()), cam_gt(rig.cameras.size()),
      cam_gain(rig.cameras.size());
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    const fs::path dir = mav0 / fmt::format("cam{}", i);
    if (auto s = make_dir(dir / "data"); !s) return s;
    if (w.depth_maps) {
      if (auto s = make_dir(dir / "depth"); !s) return s;
    }
    if (auto s = write_text(dir / "sensor.yaml",
                            camera_sensor_yaml(rig.cameras[i], static_cast<int>(i), o.camera_rate_hz));
        !s) {
      return s;
    }
    if (auto s = cam_csv[i].open(dir / "data.csv", "#timestamp [ns],filename\n"); !s) return s;
    if (o.exposure_steps.enabled()) {
      if (auto s = cam_gain[i].open(dir / "exposure_gain.csv", "#timestamp [ns],gain (auto-exposure, 1 = nominal)\n");
          !s) {
        return s;
      }
    }
    if (auto s = cam_gt[i].open(out / fmt::format("groundtruth_cam{}.csv", i),
                                "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w,q_x,q_y,q_z  "
                                "(T_world_cam at the image stamp)\n");
        !s) {
      return s;
    }
  }
  CsvAppender lidar_csv;
  const fs::path lidar_dir = mav0 / "lidar0";
  if (rig.lidar) {
    if (auto s = make_dir(lidar_dir / "data"); !s) return s;
    if (w.lidar_exact) {
      if (auto s = make_dir(lidar_dir / "exact"); !s) return s;
    }
    if (auto s = write_text(lidar_dir / "sensor.yaml", lidar_sensor_yaml(*rig.lidar, o.rig.lidar)); !s) {
      return s;
    }
    if (auto s = lidar_csv.open(lidar_dir / "data.csv", "#timestamp [ns],filename\n"); !s) return s;
  }

  const std::int64_t n = std::max(seq.frame_count(), seq.scan_count());
  const std::int64_t total = seq.frame_count() + seq.scan_count();
  std::int64_t done = 0;
  for (std::int64_t k = 0; k < n; ++k) {
    if (w.stop && w.stop->load()) {
      return fail(fmt::format("{}: interrupted after {} of {} items", out_dir, done, total));
    }
    if (k < seq.frame_count()) {
      const Frame f = seq.frame(k, w.depth_maps);
      for (std::size_t i = 0; i < f.images.size(); ++i) {
        const fs::path dir = mav0 / fmt::format("cam{}", i);
        const std::string name = fmt::format("{}.png", f.stamp_ns);
        if (auto s = write_png(f.images[i], (dir / "data" / name).string()); !s) return s;
        if (w.depth_maps) {
          if (auto s = write_range_png_mm(f.ranges[i], (dir / "depth" / name).string()); !s) return s;
        }
        if (auto s = cam_csv[i].line(fmt::format("{},{}\n", f.stamp_ns, name)); !s) return s;
        if (o.exposure_steps.enabled()) {
          if (auto s = cam_gain[i].line(fmt::format("{},{}\n", f.stamp_ns, num(f.exposure_gain[i]))); !s) return s;
        }
        const Eigen::Quaterniond q(f.T_world_cam[i].linear());
        const Eigen::Vector3d p = f.T_world_cam[i].translation();
        if (auto s = cam_gt[i].line(fmt::format("{},{:.9f},{:.9f},{:.9f},{:.12f},{:.12f},{:.12f},{:.12f}\n",
                                                f.stamp_ns, p.x(), p.y(), p.z(), q.w(), q.x(), q.y(), q.z()));
            !s) {
          return s;
        }
      }
      ++done;
    }
    if (k < seq.scan_count()) {
      const LidarScan scan = seq.scan(k);
      const std::string name = fmt::format("{}.bin", scan.stamp_ns);
      if (auto s = write_scan(scan, lidar_dir / "data" / name); !s) return s;
      if (w.lidar_exact) {
        if (auto s = write_scan(seq.exact_scan(k), lidar_dir / "exact" / name); !s) return s;
      }
      if (auto s = lidar_csv.line(fmt::format("{},{}\n", scan.stamp_ns, name)); !s) return s;
      ++done;
    }
    if (w.progress) w.progress(done, total);
  }
  return ok_status();
}

}  // namespace omnislam::sim
