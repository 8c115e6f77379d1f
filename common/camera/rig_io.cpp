#include "common/camera/rig_io.hpp"

#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include "common/core/limits.hpp"
#include "common/core/yaml_section.hpp"

namespace omnislam {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// Where we are in a file: "file: cam1.intrinsics".
struct Where {
  std::string source;
  std::string path;  // key path inside the file, "" at the top

  Where key(const std::string& k) const { return {source, path.empty() ? k : path + "." + k}; }
  Where index(size_t i) const { return {source, fmt::format("{}[{}]", path, i)}; }
  Error error(const std::string& reason) const {
    return fail(path.empty() ? fmt::format("{}: {}", source, reason)
                             : fmt::format("{}: {}: {}", source, path, reason));
  }
};

Result<std::string> read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(fmt::format("{}: cannot open file", path));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Status write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return fail(fmt::format("{}: cannot open file for writing", path));
  out << text;
  if (!out) return fail(fmt::format("{}: write failed", path));
  return ok_status();
}

Result<YAML::Node> load_yaml(const std::string& text, const std::string& source) {
  // OpenCV (CamOdoCal, EuRoC sensor.yaml) writes a "%YAML:1.0" directive that
  // yaml-cpp rejects; drop such lines.
  std::stringstream in(text), body;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("%YAML", 0) == 0) continue;
    body << line << '\n';
  }
  try {
    YAML::Node root = YAML::Load(body.str());
    if (!root.IsMap()) return fail(fmt::format("{}: top level is not a YAML map", source));
    return root;
  } catch (const YAML::Exception& e) {
    return fail(fmt::format("{}: YAML syntax error: {}", source, e.what()));
  }
}

Result<YAML::Node> get(const YAML::Node& parent, const std::string& k, const Where& w) {
  // operator[] on a scalar or a list throws (yaml-cpp): `mirror_parameters: 1.6`.
  if (parent.IsScalar() || parent.IsSequence()) return w.error(fmt::format("expected a map (with key {})", k));
  const YAML::Node n = parent[k];
  if (!n) return w.key(k).error("missing key");
  return n;
}

Result<double> as_number(const YAML::Node& n, const Where& w) {
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v)) return w.error("not a number");
  if (!std::isfinite(v)) return w.error(fmt::format("non-finite value '{}'", n.Scalar()));
  return v;
}

/// A list of numbers; `expected` < 0 accepts any count.
Result<std::vector<double>> get_numbers(const YAML::Node& parent, const std::string& k,
                                        const Where& w, int expected = -1,
                                        const std::string& why = "") {
  auto n = get(parent, k, w);
  if (!n) return n.error();
  const Where wk = w.key(k);
  if (!n->IsSequence()) return wk.error("expected a list of numbers");
  if (expected >= 0 && n->size() != static_cast<size_t>(expected)) {
    return wk.error(fmt::format("expected {} values{}, got {}", expected, why, n->size()));
  }
  std::vector<double> out;
  for (size_t i = 0; i < n->size(); ++i) {
    auto v = as_number((*n)[i], wk.index(i));
    if (!v) return v.error();
    out.push_back(*v);
  }
  return out;
}

Result<std::string> get_string(const YAML::Node& parent, const std::string& k, const Where& w) {
  auto n = get(parent, k, w);
  if (!n) return n.error();
  if (!n->IsScalar()) return w.key(k).error("expected a string");
  return n->Scalar();
}

Result<std::array<int, 2>> get_resolution(const YAML::Node& parent, const std::string& k,
                                          const Where& w) {
  auto v = get_numbers(parent, k, w, 2, " [width, height]");
  if (!v) return v.error();
  const double wd = (*v)[0], ht = (*v)[1];
  if (wd < 1 || ht < 1 || wd != std::floor(wd) || ht != std::floor(ht)) {
    return w.key(k).error(fmt::format("width and height must be positive integers, got {} {}", wd, ht));
  }
  if (wd > limits::kMaxImageSide || ht > limits::kMaxImageSide) {
    return w.key(k).error(fmt::format("{}x{} px: each side must be at most {} (limits::kMaxImageSide)", wd, ht,
                                      limits::kMaxImageSide));
  }
  return std::array<int, 2>{static_cast<int>(wd), static_cast<int>(ht)};
}

/// 4x4 as a list of 4 rows of 4 numbers (Kalibr's layout) or as a map with a
/// row-major `data:` list of 16 numbers (EuRoC sensor.yaml, OpenCV matrices;
/// `rows`/`cols`, when present, must be 4).
Result<Eigen::Isometry3d> get_pose(const YAML::Node& parent, const std::string& k,
                                   const Where& w) {
  auto n = get(parent, k, w);
  if (!n) return n.error();
  const Where wk = w.key(k);
  Eigen::Matrix4d T;
  if (n->IsMap()) {
    for (const char* dim : {"rows", "cols"}) {
      if (!(*n)[dim]) continue;
      auto v = as_number((*n)[dim], wk.key(dim));
      if (!v) return v.error();
      if (*v != 4) return wk.key(dim).error(fmt::format("expected 4, got {}", *v));
    }
    auto data = get_numbers(*n, "data", wk, 16, " (row-major 4x4)");
    if (!data) return data.error();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T(r, c) = (*data)[static_cast<size_t>(4 * r + c)];
    auto pose = make_pose(T, "");
    if (!pose) return wk.error(pose.error().message);
    return pose;
  }
  if (!n->IsSequence() || n->size() != 4) {
    return wk.error("expected 4 rows of 4 numbers, or a map with a row-major 'data:' list of 16");
  }
  for (int r = 0; r < 4; ++r) {
    const YAML::Node row = (*n)[r];
    if (!row.IsSequence() || row.size() != 4) {
      return wk.index(r).error(fmt::format("expected 4 values, got {}", row.IsSequence() ? row.size() : 0));
    }
    for (int c = 0; c < 4; ++c) {
      auto v = as_number(row[c], wk.index(r).index(c));
      if (!v) return v.error();
      T(r, c) = *v;
    }
  }
  auto pose = make_pose(T, "");
  if (!pose) return wk.error(pose.error().message);
  return pose;
}

Result<Camera> make_camera(const std::string& model, const std::vector<double>& params,
                           std::array<int, 2> resolution, ValidArea area, const Where& w) {
  auto m = make_camera_model(model, params);
  if (!m) return w.error(m.error().message);
  Camera cam(std::move(*m), resolution[0], resolution[1], area);
  if (auto st = cam.validate(); !st) return w.error(st.error().message);
  return cam;
}

void emit_pose(YAML::Emitter& e, const Eigen::Isometry3d& T) {
  e << YAML::BeginSeq;
  for (int r = 0; r < 4; ++r) {
    e << YAML::Flow << YAML::BeginSeq;
    for (int c = 0; c < 4; ++c) e << T.matrix()(r, c);
    e << YAML::EndSeq;
  }
  e << YAML::EndSeq;
}

void emit_numbers(YAML::Emitter& e, const std::vector<double>& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (double x : v) e << x;
  e << YAML::EndSeq;
}

// ---------------------------------------------------------------- Kalibr ---

/// Kalibr (camera_model, distortion_model, intrinsics, coeffs) -> our model.
Result<Camera> kalibr_camera(const YAML::Node& cam, const Where& w) {
  auto cm = get_string(cam, "camera_model", w);
  if (!cm) return cm.error();
  auto dm = get_string(cam, "distortion_model", w);
  if (!dm) return dm.error();
  auto res = get_resolution(cam, "resolution", w);
  if (!res) return res.error();
  struct Layout {
    int n_intrinsics;
    std::string names;
  };
  const std::string& c = *cm;
  std::optional<Layout> layout;
  if (c == "pinhole") layout = Layout{4, "[fu, fv, pu, pv]"};
  if (c == "omni") layout = Layout{5, "[xi, fu, fv, pu, pv]"};
  if (c == "eucm") layout = Layout{6, "[alpha, beta, fu, fv, pu, pv]"};
  if (c == "ds") layout = Layout{6, "[xi, alpha, fu, fv, pu, pv]"};
  if (!layout) {
    return w.key("camera_model").error(fmt::format("unsupported camera_model '{}' (pinhole, omni, eucm, ds)", c));
  }
  const std::string& d = *dm;
  int n_dist = -1;
  if (d == "none") n_dist = 0;
  if (d == "radtan" && (c == "pinhole" || c == "omni")) n_dist = 4;
  if (d == "equidistant" && c == "pinhole") n_dist = 4;
  if (n_dist < 0) {
    return w.key("distortion_model").error(fmt::format("unsupported distortion_model '{}' for camera_model '{}'", d, c));
  }
  auto in = get_numbers(cam, "intrinsics", w, layout->n_intrinsics,
                        fmt::format(" {} for camera_model '{}'", layout->names, c));
  if (!in) return in.error();
  std::vector<double> dist(4, 0.0);
  if (n_dist > 0 || cam["distortion_coeffs"]) {
    auto dc = get_numbers(cam, "distortion_coeffs", w, n_dist,
                          fmt::format(" for distortion_model '{}'", d));
    if (!dc) return dc.error();
    std::copy(dc->begin(), dc->end(), dist.begin());
  }
  const std::vector<double>& k = *in;
  std::string model;
  std::vector<double> p;
  if (c == "pinhole" && d == "equidistant") {
    model = "kannala-brandt";
    p = {k[0], k[1], k[2], k[3], dist[0], dist[1], dist[2], dist[3]};
  } else if (c == "pinhole") {
    model = "pinhole-radtan";
    p = {k[0], k[1], k[2], k[3], dist[0], dist[1], dist[2], dist[3], 0.0};
  } else if (c == "omni") {
    model = "mei";
    p = {k[1], k[2], k[3], k[4], k[0], dist[0], dist[1], dist[2], dist[3]};
  } else if (c == "eucm") {
    model = "eucm";
    p = {k[2], k[3], k[4], k[5], k[0], k[1]};
  } else {
    model = "double-sphere";
    p = {k[2], k[3], k[4], k[5], k[0], k[1]};
  }
  return make_camera(model, p, *res, {}, w.key("intrinsics"));
}

struct KalibrOut {
  std::string camera_model, distortion_model;
  std::vector<double> intrinsics, coeffs;
};

Result<KalibrOut> to_kalibr(const CameraModel& m) {
  const std::vector<double> p = m.params_vector();
  const std::string_view n = m.name();
  if (n == "pinhole-radtan") {
    if (p[8] != 0.0) return fail("pinhole-radtan with k3 != 0 has no Kalibr equivalent");
    return KalibrOut{"pinhole", "radtan", {p[0], p[1], p[2], p[3]}, {p[4], p[5], p[6], p[7]}};
  }
  if (n == "kannala-brandt")
    return KalibrOut{"pinhole", "equidistant", {p[0], p[1], p[2], p[3]}, {p[4], p[5], p[6], p[7]}};
  if (n == "mei")
    return KalibrOut{"omni", "radtan", {p[4], p[0], p[1], p[2], p[3]}, {p[5], p[6], p[7], p[8]}};
  if (n == "eucm") return KalibrOut{"eucm", "none", {p[4], p[5], p[0], p[1], p[2], p[3]}, {}};
  if (n == "double-sphere") return KalibrOut{"ds", "none", {p[4], p[5], p[0], p[1], p[2], p[3]}, {}};
  return fail(fmt::format("model '{}' has no Kalibr equivalent", n));
}

// -------------------------------------------------------------- our YAML ---

constexpr int kRigVersion = 1;

Result<ValidArea> read_valid_area(const YAML::Node& cam, const Where& w) {
  ValidArea area;
  if (cam["max_angle_deg"]) {
    auto v = as_number(cam["max_angle_deg"], w.key("max_angle_deg"));
    if (!v) return v.error();
    if (!(*v > 0.0 && *v <= 180.0)) return w.key("max_angle_deg").error("must be in (0, 180]");
    area.max_angle_rad = *v * kDeg;
  }
  if (cam["valid_circle"]) {
    auto c = get_numbers(cam, "valid_circle", w, 3, " [cx, cy, radius]");
    if (!c) return c.error();
    if (!((*c)[2] > 0.0)) return w.key("valid_circle").error("radius must be > 0");
    area.circle_cx = (*c)[0];
    area.circle_cy = (*c)[1];
    area.circle_radius = (*c)[2];
  }
  return area;
}

Result<RigCamera> read_rig_camera(const YAML::Node& cam, const Where& w) {
  if (!cam.IsMap()) return w.error("expected a map");
  auto name = get_string(cam, "name", w);
  if (!name) return name.error();
  auto model = get_string(cam, "model", w);
  if (!model) return model.error();
  auto params = get_numbers(cam, "params", w);
  if (!params) return params.error();
  auto res = get_resolution(cam, "resolution", w);
  if (!res) return res.error();
  auto area = read_valid_area(cam, w);
  if (!area) return area.error();
  auto T = get_pose(cam, "T_rig_cam", w);
  if (!T) return T.error();
  auto camera = make_camera(*model, *params, *res, *area, w.key("params"));
  if (!camera) return camera.error();
  return RigCamera{*name, std::move(*camera), *T};
}

}  // namespace

Result<Eigen::Isometry3d> make_pose(const Eigen::Matrix4d& T, const std::string& what) {
  const std::string prefix = what.empty() ? "" : what + ": ";
  if (!T.allFinite()) return fail(prefix + "non-finite value");
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9) {
    return fail(prefix + "last row must be [0, 0, 0, 1]");
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-6 || R.determinant() < 0.0) {
    return fail(prefix + fmt::format("rotation is not orthonormal with det +1 "
                                     "(max |R^T R - I| = {:.3g}, det = {:.6g})",
                                     err, R.determinant()));
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = R;
  out.translation() = T.topRightCorner<3, 1>();
  return out;
}

static Result<Rig> parse_kalibr_camchain_unguarded(const std::string& text, const std::string& source,
                                  const KalibrReadOptions& options, std::string* rig_frame) {
  auto root = load_yaml(text, source);
  if (!root) return root.error();
  const Where top{source, ""};
  if (!(*root)["cam0"]) return top.key("cam0").error("missing key (no camera in the file)");
  // camchain-imucam.yaml: cam0 has T_cam_imu, so the rig frame is the IMU's.
  if (!(*root)["cam0"].IsMap()) return top.key("cam0").error("expected a map");
  const bool imu_frame = static_cast<bool>((*root)["cam0"]["T_cam_imu"]);
  Rig rig;
  Eigen::Isometry3d T_cnm1_rig = options.T_rig_cam0.inverse();
  for (int n = 0; (*root)[fmt::format("cam{}", n)]; ++n) {
    const std::string name = fmt::format("cam{}", n);
    const YAML::Node cam = (*root)[name];
    const Where w = top.key(name);
    if (!cam.IsMap()) return w.error("expected a map");
    auto camera = kalibr_camera(cam, w);
    if (!camera) return camera.error();
    std::optional<Eigen::Isometry3d> T_cn_rig;
    if (n > 0 && cam["T_cn_cnm1"]) {
      auto T = get_pose(cam, "T_cn_cnm1", w);
      if (!T) return T.error();
      T_cn_rig = *T * T_cnm1_rig;  // p_cn = T_cn_cnm1 * p_cnm1
    }
    if (cam["T_cam_imu"]) {
      if (!imu_frame) {
        return w.key("T_cam_imu").error("given for this camera but not for cam0: "
                                        "the rig frame would be ambiguous");
      }
      auto T_cam_imu = get_pose(cam, "T_cam_imu", w);
      if (!T_cam_imu) return T_cam_imu.error();
      if (T_cn_rig) {  // both: they must describe the same pose
        const Eigen::Isometry3d d = *T_cn_rig * T_cam_imu->inverse();
        const double dt = d.translation().norm(), dr = Eigen::AngleAxisd(d.linear()).angle();
        if (dt > 1e-4 || dr > 1e-4) {
          return w.key("T_cam_imu").error(fmt::format(
              "disagrees with T_cn_cnm1 chained from cam0 by {:.3g} m, {:.3g} rad", dt, dr));
        }
      }
      T_cn_rig = *T_cam_imu;
    } else if (n == 0) {
      T_cn_rig = T_cnm1_rig;
    } else if (!T_cn_rig) {
      return w.key("T_cn_cnm1").error(imu_frame ? "missing key (and no T_cam_imu)" : "missing key");
    }
    rig.cameras.push_back({name, std::move(*camera), T_cn_rig->inverse()});
    T_cnm1_rig = *T_cn_rig;
  }
  if (rig_frame) *rig_frame = imu_frame ? "imu (Kalibr T_cam_imu)" : "cam0";
  return rig;
}

Result<Rig> parse_kalibr_camchain(const std::string& text, const std::string& source,
                                  const KalibrReadOptions& options, std::string* rig_frame) {
  return yaml_section::guarded(source, [&] { return parse_kalibr_camchain_unguarded(text, source, options, rig_frame); });
}

Result<Rig> read_kalibr_camchain(const std::string& path, const KalibrReadOptions& options,
                                 std::string* rig_frame) {
  auto text = read_file(path);
  if (!text) return text.error();
  return parse_kalibr_camchain(*text, path, options, rig_frame);
}

static Result<Eigen::Isometry3d> read_yaml_pose_unguarded(const std::string& path, const std::string& key) {
  auto text = read_file(path);
  if (!text) return text.error();
  auto root = load_yaml(*text, path);
  if (!root) return root.error();
  return get_pose(*root, key, Where{path, ""});
}

Result<Eigen::Isometry3d> read_yaml_pose(const std::string& path, const std::string& key) {
  return yaml_section::guarded(path, [&] { return read_yaml_pose_unguarded(path, key); });
}

static Result<RigCamera> read_euroc_camera_yaml_unguarded(const std::string& path, const std::string& name) {
  auto text = read_file(path);
  if (!text) return text.error();
  auto root = load_yaml(*text, path);
  if (!root) return root.error();
  const Where top{path, ""};
  auto T_BS = get_pose(*root, "T_BS", top);
  if (!T_BS) return T_BS.error();
  auto res = get_resolution(*root, "resolution", top);
  if (!res) return res.error();
  std::string model = "pinhole", dm = "radial-tangential";
  for (auto [key, value] : {std::pair{"camera_model", &model}, std::pair{"distortion_model", &dm}}) {
    if (!(*root)[key]) continue;
    auto v = get_string(*root, key, top);
    if (!v) return v.error();
    *value = *v;
  }
  if (model != "pinhole") return top.key("camera_model").error(fmt::format("'{}': only pinhole is known", model));
  auto params = get_numbers(*root, "intrinsics", top, 4, " [fu, fv, cu, cv]");
  if (!params) return params.error();
  auto dist = get_numbers(*root, "distortion_coefficients", top);
  if (!dist) return dist.error();
  std::string ours;
  if (dm == "radial-tangential" || dm == "radtan") {
    if (dist->size() != 4 && dist->size() != 5) {
      return top.key("distortion_coefficients")
          .error(fmt::format("expected 4 (k1 k2 p1 p2) or 5 values (+ k3), got {}", dist->size()));
    }
    ours = "pinhole-radtan";
  } else if (dm == "equidistant") {
    if (dist->size() != 4) {
      return top.key("distortion_coefficients").error(fmt::format("expected 4 values (k1..k4), got {}", dist->size()));
    }
    ours = "kannala-brandt";
  } else {
    return top.key("distortion_model").error(fmt::format("'{}' is not radial-tangential or equidistant", dm));
  }
  params->insert(params->end(), dist->begin(), dist->end());
  auto camera = make_camera(ours, *params, *res, {}, top.key("intrinsics"));
  if (!camera) return camera.error();
  return RigCamera{name, std::move(*camera), *T_BS};
}

Result<RigCamera> read_euroc_camera_yaml(const std::string& path, const std::string& name) {
  return yaml_section::guarded(path, [&] { return read_euroc_camera_yaml_unguarded(path, name); });
}

static Result<LidarCameraExtrinsic> read_lidar_camera_yaml_unguarded(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  auto root = load_yaml(*text, path);
  if (!root) return root.error();
  const Where top{path, ""};
  const bool cam_lidar = static_cast<bool>((*root)["T_cam_lidar"]);
  const bool lidar_cam = static_cast<bool>((*root)["T_lidar_cam"]);
  if (cam_lidar == lidar_cam) {
    return top.error(cam_lidar ? "both T_cam_lidar and T_lidar_cam: give one"
                               : "missing key T_cam_lidar (or T_lidar_cam)");
  }
  LidarCameraExtrinsic out;
  if ((*root)["camera"]) {
    auto c = get_string(*root, "camera", top);
    if (!c) return c.error();
    out.camera = *c;
  }
  auto T = get_pose(*root, cam_lidar ? "T_cam_lidar" : "T_lidar_cam", top);
  if (!T) return T.error();
  out.T_cam_lidar = cam_lidar ? *T : T->inverse();
  return out;
}

Result<LidarCameraExtrinsic> read_lidar_camera_yaml(const std::string& path) {
  return yaml_section::guarded(path, [&] { return read_lidar_camera_yaml_unguarded(path); });
}

Result<std::string> format_kalibr_camchain(const Rig& rig) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  for (size_t n = 0; n < rig.cameras.size(); ++n) {
    const RigCamera& rc = rig.cameras[n];
    auto k = to_kalibr(rc.camera.model());
    if (!k) return k.error().context(fmt::format("camera '{}'", rc.name));
    e << YAML::Key << fmt::format("cam{}", n) << YAML::Value << YAML::BeginMap;
    if (n > 0) {
      const Eigen::Isometry3d T_cn_cnm1 = rc.T_rig_cam.inverse() * rig.cameras[n - 1].T_rig_cam;
      e << YAML::Key << "T_cn_cnm1" << YAML::Value;
      emit_pose(e, T_cn_cnm1);
    }
    e << YAML::Key << "camera_model" << YAML::Value << k->camera_model;
    e << YAML::Key << "distortion_coeffs" << YAML::Value;
    emit_numbers(e, k->coeffs);
    e << YAML::Key << "distortion_model" << YAML::Value << k->distortion_model;
    e << YAML::Key << "intrinsics" << YAML::Value;
    emit_numbers(e, k->intrinsics);
    e << YAML::Key << "resolution" << YAML::Value;
    emit_numbers(e, {double(rc.camera.width()), double(rc.camera.height())});
    e << YAML::Key << "rostopic" << YAML::Value << ("/" + rc.name + "/image_raw");
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

Status write_kalibr_camchain(const Rig& rig, const std::string& path) {
  auto text = format_kalibr_camchain(rig);
  if (!text) return text.error().context(path);
  return write_file(path, *text);
}

static Result<Rig> parse_rig_yaml_unguarded(const std::string& text, const std::string& source) {
  auto root = load_yaml(text, source);
  if (!root) return root.error();
  const Where top{source, ""};
  auto version = get(*root, "omnislam_rig_version", top);
  if (!version) return version.error();
  auto v = as_number(*version, top.key("omnislam_rig_version"));
  if (!v) return v.error();
  if (*v != kRigVersion) {
    return top.key("omnislam_rig_version").error(fmt::format("unsupported version {} (expected {})", *v, kRigVersion));
  }
  auto cams = get(*root, "cameras", top);
  if (!cams) return cams.error();
  if (!cams->IsSequence() || cams->size() == 0) {
    return top.key("cameras").error("expected a non-empty list of cameras");
  }
  Rig rig;
  for (size_t i = 0; i < cams->size(); ++i) {
    auto rc = read_rig_camera((*cams)[i], top.key("cameras").index(i));
    if (!rc) return rc.error();
    for (const RigCamera& other : rig.cameras) {
      if (other.name == rc->name) {
        return top.key("cameras").index(i).key("name").error(fmt::format("duplicate camera name '{}'", rc->name));
      }
    }
    rig.cameras.push_back(std::move(*rc));
  }
  if (const YAML::Node lidar = (*root)["lidar"]) {
    const Where w = top.key("lidar");
    if (!lidar.IsMap()) return w.error("expected a map");
    auto name = get_string(lidar, "name", w);
    if (!name) return name.error();
    auto T = get_pose(lidar, "T_rig_lidar", w);
    if (!T) return T.error();
    rig.lidar = RigLidar{*name, *T};
  }
  return rig;
}

Result<Rig> parse_rig_yaml(const std::string& text, const std::string& source) {
  return yaml_section::guarded(source, [&] { return parse_rig_yaml_unguarded(text, source); });
}

Result<Rig> read_rig_yaml(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  return parse_rig_yaml(*text, path);
}

std::string format_rig_yaml(const Rig& rig) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "omnislam_rig_version" << YAML::Value << kRigVersion;
  e << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const RigCamera& rc : rig.cameras) {
    const Camera& c = rc.camera;
    e << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << rc.name;
    e << YAML::Key << "model" << YAML::Value << std::string(c.model().name());
    e << YAML::Key << "params" << YAML::Value;
    emit_numbers(e, c.model().params_vector());
    e << YAML::Key << "resolution" << YAML::Value;
    emit_numbers(e, {double(c.width()), double(c.height())});
    const ValidArea& a = c.valid_area();
    if (a.max_angle_rad < M_PI) {
      e << YAML::Key << "max_angle_deg" << YAML::Value << a.max_angle_rad / kDeg;
    }
    if (a.has_circle()) {
      e << YAML::Key << "valid_circle" << YAML::Value;
      emit_numbers(e, {a.circle_cx, a.circle_cy, a.circle_radius});
    }
    e << YAML::Key << "T_rig_cam" << YAML::Value;
    emit_pose(e, rc.T_rig_cam);
    e << YAML::EndMap;
  }
  e << YAML::EndSeq;
  if (rig.lidar) {
    e << YAML::Key << "lidar" << YAML::Value << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << rig.lidar->name;
    e << YAML::Key << "T_rig_lidar" << YAML::Value;
    emit_pose(e, rig.lidar->T_rig_lidar);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

Status write_rig_yaml(const Rig& rig, const std::string& path) {
  return write_file(path, format_rig_yaml(rig));
}

static Result<RigCamera> parse_camodocal_yaml_unguarded(const std::string& text, const std::string& source) {
  auto root = load_yaml(text, source);
  if (!root) return root.error();
  const Where top{source, ""};
  auto type = get_string(*root, "model_type", top);
  if (!type) return type.error();
  if (*type != "MEI") return top.key("model_type").error(fmt::format("unsupported model_type '{}' (MEI)", *type));
  auto name = get_string(*root, "camera_name", top);
  if (!name) return name.error();
  std::array<double, 2> size{};
  const char* size_keys[2] = {"image_width", "image_height"};
  for (int i = 0; i < 2; ++i) {
    auto n = get(*root, size_keys[i], top);
    if (!n) return n.error();
    auto v = as_number(*n, top.key(size_keys[i]));
    if (!v) return v.error();
    size[i] = *v;
  }
  // params in our order: gamma1 gamma2 u0 v0 xi k1 k2 p1 p2
  const std::pair<const char*, const char*> keys[] = {
      {"projection_parameters", "gamma1"}, {"projection_parameters", "gamma2"},
      {"projection_parameters", "u0"},     {"projection_parameters", "v0"},
      {"mirror_parameters", "xi"},         {"distortion_parameters", "k1"},
      {"distortion_parameters", "k2"},     {"distortion_parameters", "p1"},
      {"distortion_parameters", "p2"}};
  std::vector<double> p;
  for (const auto& [group, key] : keys) {
    auto g = get(*root, group, top);
    if (!g) return g.error();
    auto n = get(*g, key, top.key(group));
    if (!n) return n.error();
    auto v = as_number(*n, top.key(group).key(key));
    if (!v) return v.error();
    p.push_back(*v);
  }
  auto cam = make_camera("mei", p, {static_cast<int>(size[0]), static_cast<int>(size[1])}, {}, top);
  if (!cam) return cam.error();
  return RigCamera{*name, std::move(*cam), Eigen::Isometry3d::Identity()};
}

Result<RigCamera> parse_camodocal_yaml(const std::string& text, const std::string& source) {
  return yaml_section::guarded(source, [&] { return parse_camodocal_yaml_unguarded(text, source); });
}

Result<RigCamera> read_camodocal_yaml(const std::string& path) {
  auto text = read_file(path);
  if (!text) return text.error();
  return parse_camodocal_yaml(*text, path);
}

}  // namespace omnislam
