#include "common/dataset/convert.hpp"

#include "common/msg/rig_calibration.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::dataset {

msg::Image to_msg(const ImageEvent& e, std::uint64_t frame_seq, std::uint64_t image_seq,
                  const std::string& camera_name) {
  msg::Image m;
  m.trace().exposure_ns(e.stamp_ns);
  m.trace().frame_seq(frame_seq);
  m.camera_index(static_cast<std::uint32_t>(e.camera_index));
  m.camera_name(camera_name.substr(0, 64));
  m.image_seq(image_seq);
  m.width(e.width);
  m.height(e.height);
  m.encoding(e.encoding);
  m.step(e.step);
  m.data(e.data);
  return m;
}

msg::PointCloud to_msg(const ScanEvent& e, std::uint64_t frame_seq, std::uint64_t scan_seq) {
  msg::PointCloud m;
  m.trace().exposure_ns(e.stamp_ns);
  m.trace().frame_seq(frame_seq);
  m.sensor_name(e.sensor_name.substr(0, 64));
  m.scan_seq(scan_seq);
  m.num_points(static_cast<std::uint32_t>(e.num_points()));
  m.xyz(e.xyz);
  m.intensity(e.intensity);
  m.ring(e.ring);
  m.time_offset_ns(e.time_offset_ns);
  return m;
}

std::uint64_t FrameCounter::on_image(TimeNs stamp_ns) {
  if (!started_) {
    started_ = true;
    stamp_ = stamp_ns;
    frame_ = 0;
  } else if (stamp_ns != stamp_) {
    stamp_ = stamp_ns;
    ++frame_;
  }
  return frame_;
}

Result<ConvertStats> dataset_to_mcap(DatasetReader& in, ContractMcapWriter& out,
                                     const std::function<Status(ImageEvent&)>& prepare) {
  ConvertStats st;
  FrameCounter frames;
  std::map<int, std::uint64_t> image_seq;
  std::uint64_t scan_seq = 0;
  std::optional<CalibrationEvent> pending;  // written with the first data stamp
  std::vector<std::string> names;
  while (true) {
    auto e = in.next();
    if (!e) return e.error();
    if (!*e) break;
    if (auto* c = std::get_if<CalibrationEvent>(&**e)) {
      names.clear();
      for (const auto& cam : c->rig.cameras) names.push_back(cam.name);
      pending = std::move(*c);
      continue;
    }
    const TimeNs t = event_stamp(**e);
    if (pending) {
      const auto m = msg::to_msg(pending->rig, pending->rig_name, t);
      if (auto s = out.write(topics::kRigCalibration, m, static_cast<std::uint64_t>(t)); !s) return s.error();
      pending.reset();
      ++st.calibrations;
    }
    if (auto* im = std::get_if<ImageEvent>(&**e)) {
      if (prepare)
        if (auto s = prepare(*im); !s) return s.error().context(im->source);
      const std::string name = im->camera_index < static_cast<int>(names.size())
                                   ? names[im->camera_index]
                                   : "cam" + std::to_string(im->camera_index);
      const auto m = to_msg(*im, frames.on_image(im->stamp_ns), image_seq[im->camera_index]++, name);
      if (auto s = out.write(topics::camera_image(im->camera_index), m, static_cast<std::uint64_t>(t)); !s)
        return s.error();
      ++st.images;
      st.image_bytes += im->data.size();
    } else {
      const auto& sc = std::get<ScanEvent>(**e);
      const auto m = to_msg(sc, frames.current(), scan_seq++);
      if (auto s = out.write(topics::kLidarScan, m, static_cast<std::uint64_t>(t)); !s) return s.error();
      ++st.scans;
      st.scan_points += sc.num_points();
    }
  }
  if (pending) {  // a calibration and no data
    const auto m = msg::to_msg(pending->rig, pending->rig_name, 0);
    if (auto s = out.write(topics::kRigCalibration, m, 0); !s) return s.error();
    ++st.calibrations;
  }
  return st;
}

Result<ConvertStats> dataset_to_folder(DatasetReader& in, EurocWriter& out, const PngEncoder& encode) {
  ConvertStats st;
  while (true) {
    auto e = in.next();
    if (!e) return e.error();
    if (!*e) break;
    if (auto* im = std::get_if<ImageEvent>(&**e); im && im->encoding != "png" && im->encoding != "jpeg") {
      if (!encode) return fail(im->source + ": raw " + im->encoding + " image and no PNG encoder");
      auto png = encode(*im);
      if (!png) return png.error().context(im->source);
      im->data = std::move(*png);
      im->encoding = "png";
      im->step = 0;
    }
    if (auto s = out.write(**e); !s) return s.error();
    if (std::holds_alternative<CalibrationEvent>(**e)) ++st.calibrations;
    if (auto* im = std::get_if<ImageEvent>(&**e)) {
      ++st.images;
      st.image_bytes += im->data.size();
    }
    if (auto* sc = std::get_if<ScanEvent>(&**e)) {
      ++st.scans;
      st.scan_points += sc->num_points();
    }
  }
  if (auto s = out.close(); !s) return s.error();
  return st;
}

}  // namespace omnislam::dataset
