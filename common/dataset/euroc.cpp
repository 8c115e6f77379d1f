// EuRoC/ASL folders: the layout the simulator writes (rig.yaml, camchain.yaml,
// mav0/cam<i>/{data.csv,data/,sensor.yaml}, mav0/lidar0/{data.csv,data/})
// and real EuRoC datasets (no rig.yaml, no lidar0: calibration from
// camchain.yaml or each camera's sensor.yaml). The LiDAR extrinsic, when the
// calibration has none: lidar_camera.yaml next to the camchain, else
// mav0/lidar0/sensor.yaml (T_BS) — docs/datasets.md.
#include <filesystem>
#include <cstring>
#include <sstream>

#include "common/camera/rig_io.hpp"
#include "common/core/log.hpp"
#include "common/dataset/euroc_writer.hpp"
#include "common/dataset/files.hpp"
#include "common/dataset/item_reader.hpp"

namespace omnislam::dataset {
namespace fs = std::filesystem;
using detail::Item;

namespace {

/// T_rig_lidar for a folder whose calibration has no LiDAR: from
/// <root>/lidar_camera.yaml (T_cam_lidar of one camera), else from
/// mav0/lidar0/sensor.yaml (T_BS, in the body frame: the rig frame when
/// `rig_is_body`, else placed by cam0's T_BS in mav0/cam0/sensor.yaml).
/// nullopt when neither file is there; a bad file is an error naming it.
Result<std::optional<RigLidar>> euroc_lidar(const fs::path& root, const Rig& rig, bool rig_is_body,
                                            std::string* from) {
  std::error_code ec;
  const fs::path pair = root / "lidar_camera.yaml";
  if (fs::exists(pair, ec)) {
    auto e = read_lidar_camera_yaml(pair.string());
    if (!e) return e.error();
    for (const auto& cam : rig.cameras) {
      if (cam.name != e->camera) continue;
      *from = pair.string() + " (T_cam_lidar of " + cam.name + ")";
      return std::optional<RigLidar>(RigLidar{"lidar0", cam.T_rig_cam * e->T_cam_lidar});
    }
    return fail(pair.string() + ": camera: '" + e->camera + "' is not a camera of the calibration");
  }
  const fs::path sensor = root / "mav0" / "lidar0" / "sensor.yaml";
  if (!fs::exists(sensor, ec)) return std::optional<RigLidar>();
  auto T_body_lidar = read_yaml_pose(sensor.string(), "T_BS");
  if (!T_body_lidar) return T_body_lidar.error();
  *from = sensor.string() + " (T_BS)";
  if (rig_is_body) return std::optional<RigLidar>(RigLidar{"lidar0", *T_body_lidar});
  const fs::path cam0 = root / "mav0" / "cam0" / "sensor.yaml";
  if (rig.cameras.empty() || !fs::exists(cam0, ec)) {
    return fail(sensor.string() + ": T_BS is in the body frame, but the rig frame is cam0's and " +
                cam0.string() + " (cam0's T_BS) is missing: cannot place the LiDAR; give " +
                pair.string() + " (docs/datasets.md)");
  }
  auto T_body_cam0 = read_yaml_pose(cam0.string(), "T_BS");
  if (!T_body_cam0) return T_body_cam0.error();
  *from += ", placed by " + cam0.string() + " (T_BS)";
  return std::optional<RigLidar>(
      RigLidar{"lidar0", rig.cameras[0].T_rig_cam * T_body_cam0->inverse() * *T_body_lidar});
}

}  // namespace

Result<std::unique_ptr<DatasetReader>> open_euroc(const std::string& root, DatasetOptions options) {
  const fs::path mav0 = fs::path(root) / "mav0";
  std::error_code ec;
  if (!fs::is_directory(mav0, ec)) return fail(root + ": no mav0/ folder (not an EuRoC/ASL dataset)");
  std::vector<std::string> warnings;
  auto warn = [&](const std::string& w) { warnings.push_back(w); };

  std::vector<int> cams;
  for (int i = 0; fs::is_directory(mav0 / ("cam" + std::to_string(i)), ec); ++i) cams.push_back(i);
  if (cams.empty()) return fail(mav0.string() + ": no cam0/ folder");

  CalibrationEvent cal;
  cal.rig_name = fs::path(root).filename().string();
  const fs::path rig_yaml = fs::path(root) / "rig.yaml", camchain = fs::path(root) / "camchain.yaml";
  if (fs::exists(rig_yaml, ec)) {
    auto rig = read_rig_yaml(rig_yaml.string());
    if (!rig) return rig.error();
    cal.rig = std::move(*rig);
    cal.source = rig_yaml.string();
    cal.rig_frame = "rig.yaml's rig frame";
  } else if (fs::exists(camchain, ec)) {
    auto rig = read_kalibr_camchain(camchain.string(), {}, &cal.rig_frame);
    if (!rig) return rig.error();
    cal.rig = std::move(*rig);
    cal.source = camchain.string();
  } else {
    for (int i : cams) {
      const fs::path s = mav0 / ("cam" + std::to_string(i)) / "sensor.yaml";
      auto rc = read_euroc_camera_yaml(s.string(), "cam" + std::to_string(i));
      if (!rc) {
        return fail(root + ": no rig.yaml or camchain.yaml, and " + rc.message());
      }
      cal.rig.cameras.push_back(std::move(*rc));
    }
    cal.source = (mav0 / "cam*/sensor.yaml").string();
    cal.rig_frame = "body (EuRoC T_BS)";
  }
  if (fs::is_directory(mav0 / "lidar0", ec)) {
    if (cal.rig.lidar) {
      cal.lidar_source = cal.source;
    } else {
      const bool rig_is_body = cal.rig_frame.rfind("imu", 0) == 0 || cal.rig_frame.rfind("body", 0) == 0;
      auto lidar = euroc_lidar(root, cal.rig, rig_is_body, &cal.lidar_source);
      if (!lidar) return lidar.error();
      cal.rig.lidar = *lidar;
    }
  }
  log().info("{}: calibration {}; rig frame: {}{}", root, cal.source, cal.rig_frame,
             cal.lidar_source.empty() ? "" : "; T_rig_lidar from " + cal.lidar_source);
  if (cal.rig.cameras.size() != cams.size()) {
    warn(cal.source + ": the calibration has " + std::to_string(cal.rig.cameras.size()) +
         " cameras, " + mav0.string() + " has " + std::to_string(cams.size()) + " cam folders");
  }

  std::vector<Item> items;
  auto list = [&](const fs::path& dir, int camera_index) {
    const fs::path csv = dir / "data.csv";
    auto lines = detail::read_csv(csv.string());
    if (!lines) {
      warn(csv.string() + ": missing or unreadable; no data from " + dir.filename().string());
      return;
    }
    if (lines->empty()) {
      warn(csv.string() + ": no data lines (only a header or comments); no data from " + dir.filename().string());
      return;
    }
    for (const auto& l : *lines) {
      const std::string where = csv.string() + ":" + std::to_string(l.line);
      std::int64_t stamp = 0;
      if (l.fields.size() < 2 || !detail::parse_int64(l.fields[0], stamp)) {
        warn(where + ": expected '<timestamp ns>,<file name>'; line skipped");
        continue;
      }
      items.push_back({stamp, camera_index, (dir / "data" / l.fields[1]).string(), where});
    }
  };
  for (int i : cams) list(mav0 / ("cam" + std::to_string(i)), i);
  if (fs::is_directory(mav0 / "lidar0", ec)) {
    list(mav0 / "lidar0", -1);
    if (!cal.rig.lidar) {
      warn(cal.source + ": the folder has mav0/lidar0 but no LiDAR extrinsic (not in the calibration, "
                        "no lidar_camera.yaml, no mav0/lidar0/sensor.yaml); scans are delivered in "
                        "their own frame");
    }
  }
  items = detail::sort_items(std::move(items), warn);
  auto reader = std::make_unique<detail::ItemReader>(std::move(options), "EuRoC folder " + root,
                                                     std::move(cal), std::move(items),
                                                     detail::ScanLayout{5, 4});
  for (const auto& w : warnings) reader->report(w);
  return std::unique_ptr<DatasetReader>(std::move(reader));
}

// ---- writer ----

Result<std::unique_ptr<EurocWriter>> EurocWriter::create(const std::string& root) {
  std::error_code ec;
  fs::create_directories(fs::path(root) / "mav0", ec);
  if (ec) return fail(root + ": cannot create mav0/: " + ec.message());
  return std::unique_ptr<EurocWriter>(new EurocWriter(root));
}

EurocWriter::~EurocWriter() { (void)close(); }

Result<std::ofstream*> EurocWriter::csv_for(const std::string& sensor) {
  auto it = csv_.find(sensor);
  if (it != csv_.end()) return it->second.get();
  const fs::path dir = fs::path(root_) / "mav0" / sensor;
  std::error_code ec;
  fs::create_directories(dir / "data", ec);
  if (ec) return fail(dir.string() + ": cannot create: " + ec.message());
  auto f = std::make_unique<std::ofstream>(dir / "data.csv");
  if (!*f) return fail((dir / "data.csv").string() + ": cannot create");
  *f << "#timestamp [ns],filename\n";
  return (csv_[sensor] = std::move(f)).get();
}

Status EurocWriter::write(const Event& e) {
  if (const auto* c = std::get_if<CalibrationEvent>(&e)) {
    if (auto s = write_rig_yaml(c->rig, (fs::path(root_) / "rig.yaml").string()); !s) return s;
    // Kalibr cannot express every model (equisolid) nor the LiDAR: optional.
    (void)write_kalibr_camchain(c->rig, (fs::path(root_) / "camchain.yaml").string());
    return {};
  }
  if (const auto* im = std::get_if<ImageEvent>(&e)) {
    if (im->encoding != "png" && im->encoding != "jpeg") {
      return fail("image of camera " + std::to_string(im->camera_index) + " at " +
                  std::to_string(im->stamp_ns) + " is " + im->encoding +
                  ": an EuRoC folder holds png or jpeg files (encode it first)");
    }
    const std::string sensor = "cam" + std::to_string(im->camera_index);
    auto csv = csv_for(sensor);
    if (!csv) return csv.error();
    const std::string name = std::to_string(im->stamp_ns) + (im->encoding == "png" ? ".png" : ".jpg");
    if (auto s = detail::write_bytes((fs::path(root_) / "mav0" / sensor / "data" / name).string(), im->data); !s)
      return s;
    **csv << im->stamp_ns << ',' << name << '\n';
    return {};
  }
  const auto& sc = std::get<ScanEvent>(e);
  auto csv = csv_for("lidar0");
  if (!csv) return csv.error();
  const std::size_t n = sc.num_points();
  std::vector<std::uint8_t> bytes(n * 5 * sizeof(float));
  for (std::size_t k = 0; k < n; ++k) {
    const float rec[5] = {sc.xyz[3 * k], sc.xyz[3 * k + 1], sc.xyz[3 * k + 2],
                          k < sc.intensity.size() ? sc.intensity[k] : 0.0f,
                          k < sc.time_offset_ns.size() ? static_cast<float>(sc.time_offset_ns[k] * 1e-9) : 0.0f};
    std::memcpy(bytes.data() + k * sizeof rec, rec, sizeof rec);
  }
  const std::string name = std::to_string(sc.stamp_ns) + ".bin";
  if (auto s = detail::write_bytes((fs::path(root_) / "mav0" / "lidar0" / "data" / name).string(), bytes); !s)
    return s;
  **csv << sc.stamp_ns << ',' << name << '\n';
  return {};
}

Status EurocWriter::close() {
  Status result;
  for (auto& [name, f] : csv_) {
    f->flush();
    if (!*f && result) result = fail(root_ + ": mav0/" + name + "/data.csv: write failed");
  }
  csv_.clear();
  return result;
}

}  // namespace omnislam::dataset
