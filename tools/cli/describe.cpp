#include "tools/cli/describe.hpp"

#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <tuple>

#include <fmt/format.h>

#include "common/msg/cdr.hpp"
#include "common/msg/enum_names.hpp"

namespace omnislam::cli {

namespace {

std::string trace_text(const msg::Trace& t) {
  std::string s = fmt::format("trace: exposure_ns {}  frame_seq {}", t.exposure_ns(), t.frame_seq());
  for (const auto& st : t.stages())
    s += fmt::format("  {}@{:+.3f}ms", st.stage().to_string(), (st.stamp_ns() - t.exposure_ns()) * 1e-6);
  return s + "\n";
}

std::string transform_text(const msg::Transform& T) {
  return fmt::format("t [{:.4f}, {:.4f}, {:.4f}] m  q(xyzw) [{:.5f}, {:.5f}, {:.5f}, {:.5f}]",
                     T.translation().x(), T.translation().y(), T.translation().z(), T.rotation().x(),
                     T.rotation().y(), T.rotation().z(), T.rotation().w());
}

template <class Seq, class F>
void list(std::ostringstream& os, const Seq& seq, bool full, std::size_t preview, F&& line) {
  const std::size_t n = full ? seq.size() : std::min(seq.size(), preview);
  for (std::size_t i = 0; i < n; ++i) os << "  " << line(seq[i]) << "\n";
  if (n < seq.size()) os << "  ... " << (seq.size() - n) << " more (--full to print all)\n";
}

}  // namespace

std::string describe(const msg::Image& m, bool) {
  std::ostringstream os;
  os << trace_text(m.trace());
  os << fmt::format("camera {} '{}'  image_seq {}  {}x{} {}  step {}  {} bytes\n", m.camera_index(),
                    m.camera_name().to_string(), m.image_seq(), m.width(), m.height(),
                    m.encoding().to_string(), m.step(), m.data().size());
  if (!m.data().empty()) {
    std::uint64_t sum = 0;
    std::uint8_t lo = 255, hi = 0;
    for (auto b : m.data()) {
      sum += b;
      lo = std::min(lo, b);
      hi = std::max(hi, b);
    }
    os << fmt::format("bytes: min {} max {} mean {:.1f}\n", lo, hi, double(sum) / m.data().size());
  }
  return os.str();
}

std::string describe(const msg::RigCalibration& m, bool) {
  std::ostringstream os;
  os << fmt::format("rig '{}'  stamp_ns {}  {} cameras{}\n", m.rig_name().to_string(), m.stamp_ns(),
                    m.cameras().size(), m.has_lidar() ? "  + lidar '" + m.lidar().name().to_string() + "'" : "");
  for (std::size_t i = 0; i < m.cameras().size(); ++i) {
    const auto& c = m.cameras()[i];
    std::string params;
    for (double p : c.params()) params += fmt::format("{}{:.6g}", params.empty() ? "" : ", ", p);
    os << fmt::format("  [{}] '{}' {} {}x{} [{}]\n      T_rig_cam {}\n", i, c.name().to_string(),
                      c.model().to_string(), c.width(), c.height(), params, transform_text(c.T_rig_cam()));
  }
  if (m.has_lidar())
    os << fmt::format("  lidar '{}' rings {} rate {} Hz  T_rig_lidar {}\n", m.lidar().name().to_string(),
                      m.lidar().num_rings(), m.lidar().scan_rate_hz(), transform_text(m.lidar().T_rig_lidar()));
  return os.str();
}

std::string describe(const msg::PointCloud& m, bool full) {
  std::ostringstream os;
  os << trace_text(m.trace());
  std::size_t finite = 0;
  double rmin = INFINITY, rmax = 0;
  for (std::size_t i = 0; i + 2 < m.xyz().size(); i += 3) {
    const double r = std::sqrt(double(m.xyz()[i]) * m.xyz()[i] + double(m.xyz()[i + 1]) * m.xyz()[i + 1] +
                               double(m.xyz()[i + 2]) * m.xyz()[i + 2]);
    if (!std::isfinite(r)) continue;
    ++finite;
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
  }
  os << fmt::format("sensor '{}'  scan_seq {}  {} points ({} finite, range {:.2f}..{:.2f} m)  "
                    "intensity {}  ring {}  time_offset {}\n",
                    m.sensor_name().to_string(), m.scan_seq(), m.num_points(), finite, finite ? rmin : 0.0,
                    rmax, m.intensity().empty() ? "no" : "yes", m.ring().empty() ? "no" : "yes",
                    m.time_offset_ns().empty() ? "no" : "yes");
  if (full)
    for (std::size_t i = 0; i + 2 < m.xyz().size(); i += 3)
      os << fmt::format("  {:.3f} {:.3f} {:.3f}\n", m.xyz()[i], m.xyz()[i + 1], m.xyz()[i + 2]);
  return os.str();
}

std::string describe(const msg::FeatureSet& m, bool full) {
  std::ostringstream os;
  os << trace_text(m.trace());
  os << fmt::format("camera {}  {}x{}  quota {}  candidates {}  features {}\n", m.camera_index(),
                    m.image_width(), m.image_height(), m.quota(), m.num_candidates(), m.features().size());
  list(os, m.features(), full, 5, [](const msg::Feature& f) {
    return fmt::format("id {:#x} uv ({:.2f}, {:.2f}) bearing [{:.4f}, {:.4f}, {:.4f}] age {} score {:.1f} desc {}B",
                       f.id(), f.u(), f.v(), f.bearing_cam()[0], f.bearing_cam()[1], f.bearing_cam()[2], f.age(),
                       f.score(), f.descriptor().size());
  });
  return os.str();
}

std::string describe(const msg::DepthSet& m, bool full) {
  std::ostringstream os;
  os << trace_text(m.trace());
  std::map<std::string, int> by_status;
  for (const auto& d : m.depths()) ++by_status[msg::name(d.status())];
  std::string hist;
  for (const auto& [k, v] : by_status) hist += fmt::format(" {}={}", k, v);
  os << fmt::format("camera {}  scan_stamp_ns {}  depths {}:{}\n", m.camera_index(), m.scan_stamp_ns(),
                    m.depths().size(), hist);
  list(os, m.depths(), full, 5, [](const msg::FeatureDepth& d) {
    return fmt::format("id {:#x} {} range {:.3f} m sigma {:.3f} m support {}", d.feature_id(),
                       msg::name(d.status()), d.range_m(), d.sigma_m(), d.support());
  });
  return os.str();
}

std::string describe(const msg::BudgetQuota& m, bool) {
  std::ostringstream os;
  os << trace_text(m.trace());
  os << "total_budget " << m.total_budget() << "\n";
  for (const auto& q : m.quotas())
    os << fmt::format("  camera {} quota {} weight {:.3f} selected {}\n", q.camera_index(), q.quota(), q.weight(),
                      q.selected());
  return os.str();
}

std::string describe(const msg::SelectedFeatures& m, bool full) {
  std::ostringstream os;
  os << trace_text(m.trace());
  std::map<std::uint32_t, int> per_cam;
  int with_depth = 0;
  for (const auto& o : m.observations()) {
    ++per_cam[o.camera_index()];
    with_depth += o.depth_status() == msg::DEPTH_OK;
  }
  std::string cams;
  for (const auto& [c, n] : per_cam) cams += fmt::format(" cam{}={}", c, n);
  os << fmt::format("cameras in frame {}  observations {} (with depth {}):{}\n", m.num_cameras_in_frame(),
                    m.observations().size(), with_depth, cams);
  list(os, m.observations(), full, 5, [](const msg::Observation& o) {
    return fmt::format("cam {} id {:#x} uv ({:.1f}, {:.1f}) range {:.2f} m ({})", o.camera_index(), o.feature_id(),
                       o.u(), o.v(), o.range_m(), msg::name(o.depth_status()));
  });
  return os.str();
}

std::string describe(const msg::TrackingFeedback& m, bool) {
  std::ostringstream os;
  os << trace_text(m.trace());
  os << fmt::format("inliers {}  outliers {}\n", m.inlier_ids().size(), m.outlier_ids().size());
  for (const auto& c : m.cameras())
    os << fmt::format("  camera {} inliers {} outliers {} rms {:.3f} mrad\n", c.camera_index(), c.inliers(),
                      c.outliers(), c.rms_residual_rad() * 1e3);
  return os.str();
}

std::string pose_line(const msg::RigPose& m) {
  return fmt::format("{} #{} {} {} obs {} inliers {}{}", m.trace().exposure_ns(), m.trace().frame_seq(),
                     transform_text(m.T_world_rig()), msg::name(m.state()), m.num_observations(),
                     m.num_inliers(), m.is_keyframe() ? " keyframe" : "");
}

std::string describe(const msg::RigPose& m, bool) {
  std::ostringstream os;
  os << trace_text(m.trace());
  os << "T_world_rig " << transform_text(m.T_world_rig()) << "\n";
  os << fmt::format("state {}  observations {}  inliers {}  keyframe {}  map_version {}\n", msg::name(m.state()),
                    m.num_observations(), m.num_inliers(), m.is_keyframe() ? "yes" : "no", m.map_version());
  const auto& c = m.covariance();
  os << fmt::format("sigma rho [{:.4f}, {:.4f}, {:.4f}] m  phi [{:.4f}, {:.4f}, {:.4f}] deg\n",
                    std::sqrt(std::max(0.0, c[0])), std::sqrt(std::max(0.0, c[7])), std::sqrt(std::max(0.0, c[14])),
                    std::sqrt(std::max(0.0, c[21])) * 180 / M_PI, std::sqrt(std::max(0.0, c[28])) * 180 / M_PI,
                    std::sqrt(std::max(0.0, c[35])) * 180 / M_PI);
  return os.str();
}

std::string describe(const msg::Keyframe& m, bool full) {
  std::ostringstream os;
  os << trace_text(m.trace());
  os << fmt::format("keyframe {}  T_world_rig {}  observations {}\n", m.keyframe_id(), transform_text(m.T_world_rig()),
                    m.observations().size());
  list(os, m.observations(), full, 5, [](const msg::KeyframeObservation& o) {
    return fmt::format("cam {} feature {:#x} map point {}", o.camera_index(), o.feature_id(), o.map_point_id());
  });
  return os.str();
}

std::string describe(const msg::MapPoints& m, bool full) {
  std::ostringstream os;
  int lidar = 0;
  for (const auto& p : m.points()) lidar += p.from_lidar();
  os << fmt::format("stamp_ns {}  map_version {}  {}  points {} (from lidar {})  removed {}\n", m.stamp_ns(),
                    m.map_version(), m.full_snapshot() ? "full snapshot" : "changes", m.points().size(), lidar,
                    m.removed_ids().size());
  list(os, m.points(), full, 5, [](const msg::MapPoint& p) {
    return fmt::format("id {} p_world [{:.3f}, {:.3f}, {:.3f}] sigma {:.3f} m obs {}{}", p.id(), p.p_world().x(),
                       p.p_world().y(), p.p_world().z(), p.sigma_m(), p.num_observations(),
                       p.from_lidar() ? " lidar" : "");
  });
  return os.str();
}

std::string describe(const msg::Health& m, bool) {
  std::ostringstream os;
  os << fmt::format("service '{}' on {} pid {}  state {}  stamp_ns {}\n", m.service().to_string(),
                    m.host().to_string(), m.pid(), msg::name(m.state()), m.stamp_ns());
  for (const auto& c : m.counters()) os << "  " << c.name().to_string() << " = " << c.value() << "\n";
  if (!m.last_error().to_string().empty())
    os << "  last error (" << m.last_error_ns() << "): " << m.last_error().to_string() << "\n";
  return os.str();
}

std::string describe(const msg::FrameAck& m, bool) {
  return fmt::format("service '{}' acknowledged frame {} (exposure_ns {}) at {}\n", m.service().to_string(),
                     m.frame_seq(), m.exposure_ns(), m.stamp_ns());
}

Result<std::string> describe_cdr(const std::string& type_name, const std::vector<std::uint8_t>& cdr,
                                 const std::string& topic, bool full) {
  std::optional<Result<std::string>> out;
  auto try_type = [&](auto tag) {
    using T = decltype(tag);
    if (out || type_name != msg::type_name_v<T>) return;
    if constexpr (requires(const T& m) { describe(m, full); }) {
      auto m = msg::decode<T>(cdr, topic);
      if (!m) out = Result<std::string>(m.error());
      else out = describe(*m, full);
    }
  };
  std::apply([&](auto... tags) { (try_type(tags), ...); }, msg::TopicTypes{});
  if (!out) return fail(topic + ": type '" + type_name + "' is not in the omnislam contract (" +
                        std::to_string(cdr.size()) + " bytes)");
  return *out;
}

}  // namespace omnislam::cli
