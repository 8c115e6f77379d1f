// MCAP files as datasets: ours (omgidl schemas, omnislam topics) and ROS 2
// bags (ros2msg/ros2idl schemas, CDR): sensor_msgs/msg/Image,
// CompressedImage, PointCloud2 and CameraInfo, and /tf_static
// (tf2_msgs/msg/TFMessage) for the cameras' and the LiDAR's poses in the rig.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <tuple>

#include "common/dataset/dataset.hpp"
#include "common/dataset/ros2_convert.hpp"
#include "common/dataset/tf_tree.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/ros2.hpp"

namespace omnislam::dataset {
namespace {

// ROS 2 messages are decoded with the generated classes of idl/ros2/
// (common/msg/ros2.hpp), the same ones the DDS adapters use.
template <class T>
Result<T> decode_ros(const mcap::Message& m, const std::string& where) {
  return msg::decode<T>(m.data, where);
}

std::string stamp_frame(const ros2::Header& h) { return TfTree::frame(h.frame_id()); }

enum class Kind { Ignore, Calibration, Image, Scan, RosImage, RosCompressed, RosCloud, RosInfo, RosTfStatic };

Kind kind_of(const mcap::Channel& ch, const std::map<std::uint16_t, mcap::Schema>& schemas) {
  auto s = schemas.find(ch.schema_id);
  if (s == schemas.end() || ch.message_encoding != "cdr") return Kind::Ignore;
  const auto& n = s->second.name;
  if (s->second.encoding == "omgidl") {
    if (n == msg::type_name_v<msg::RigCalibration>) return Kind::Calibration;
    if (n == msg::type_name_v<msg::Image>) return Kind::Image;
    if (n == msg::type_name_v<msg::PointCloud>) return Kind::Scan;
    return Kind::Ignore;
  }
  if (n == "sensor_msgs/msg/Image") return Kind::RosImage;
  if (n == "sensor_msgs/msg/CompressedImage") return Kind::RosCompressed;
  if (n == "sensor_msgs/msg/PointCloud2") return Kind::RosCloud;
  if (n == "sensor_msgs/msg/CameraInfo") return Kind::RosInfo;
  if (n == "tf2_msgs/msg/TFMessage" && (ch.topic == "/tf_static" || ch.topic == "tf_static"))
    return Kind::RosTfStatic;
  return Kind::Ignore;
}

std::string parent(const std::string& topic) {
  const auto p = topic.find_last_of('/');
  return p == std::string::npos ? "" : topic.substr(0, p);
}

class McapDataset : public DatasetReader {
 public:
  McapDataset(DatasetOptions o, std::unique_ptr<mcap::Reader> r)
      : DatasetReader(std::move(o)), reader_(std::move(r)) {}

  std::string description() const override { return "MCAP file " + reader_->path(); }

  Status prepare() {
    // Find the calibration before the first image: ours on the calibration
    // topic, ROS 2 from CameraInfo (first of each camera) within the first
    // messages.
    std::map<std::string, msg::CameraCalibration> infos;  // camera_info parent ns -> camera
    std::map<std::string, std::string> frame_of_topic;    // image / cloud topic -> header.frame_id
    TfTree statics;                                       // /tf_static
    std::size_t tf_static_messages = 0;
    std::size_t scanned = 0;
    while (true) {
      auto m = reader_->next();
      if (!m) return m.error();
      if (!*m) break;
      const auto& ch = reader_->channels().at((*m)->channel_id);
      const Kind k = kind_of(ch, reader_->schemas());
      if (k == Kind::Calibration) {
        auto cal = msg::decode<msg::RigCalibration>((*m)->data, ch.topic);
        if (!cal) {
          warn(reader_->path() + ": " + cal.message() + "; skipped");
          continue;
        }
        auto rig = msg::from_msg(*cal, reader_->path() + ": " + ch.topic);
        if (!rig) {
          warn(rig.message() + "; skipped");
          continue;
        }
        calibration_ = CalibrationEvent{std::move(*rig), cal->rig_name().to_string(),
                                        reader_->path() + ": " + ch.topic, {}, {}};
        calibration_bytes_ = (*m)->data;
        break;
      }
      const std::string where = reader_->path() + ": " + ch.topic + " message " + std::to_string((*m)->sequence);
      if (k == Kind::RosTfStatic) {
        auto tf = decode_ros<ros2::TFMessage>(**m, where);
        if (!tf) {
          warn(tf.message() + "; skipped");
        } else {
          ++tf_static_messages;
          for (const auto& t : tf->transforms())
            if (auto st = statics.add(t, where); !st) warn(st.message() + "; skipped");
        }
      }
      if ((k == Kind::RosImage || k == Kind::RosCompressed || k == Kind::RosCloud) &&
          !frame_of_topic.count(ch.topic)) {
        Result<ros2::Header> h = fail("");
        if (k == Kind::RosImage) {
          auto im = decode_ros<ros2::Image>(**m, where);
          h = im ? Result<ros2::Header>(im->header()) : Result<ros2::Header>(im.error());
        } else if (k == Kind::RosCompressed) {
          auto im = decode_ros<ros2::CompressedImage>(**m, where);
          h = im ? Result<ros2::Header>(im->header()) : Result<ros2::Header>(im.error());
        } else {
          auto pc = decode_ros<ros2::PointCloud2>(**m, where);
          h = pc ? Result<ros2::Header>(pc->header()) : Result<ros2::Header>(pc.error());
        }
        if (h) frame_of_topic[ch.topic] = stamp_frame(*h);
      }
      if (k == Kind::RosInfo && !infos.count(parent(ch.topic))) {
        auto info = decode_ros<ros2::CameraInfo>(**m, where);
        if (!info) {
          warn(info.message() + "; skipped");
          continue;
        }
        msg::CameraCalibration cc;
        const auto h = info->height(), w = info->width();
        const std::string dm = info->distortion_model();
        const auto& d = info->d();
        const auto& K = info->k();
        cc.width(w);
        cc.height(h);
        std::vector<double> p = {K[0], K[4], K[2], K[5]};
        if (dm == "equidistant") {
          cc.model("kannala-brandt");
          for (std::size_t i = 0; i < 4; ++i) p.push_back(i < d.size() ? d[i] : 0.0);
        } else {
          if (dm != "plumb_bob" && dm != "rational_polynomial" && !dm.empty()) {
            warn(reader_->path() + ": " + ch.topic + ": distortion model '" + dm +
                 "' read as plumb_bob (k1 k2 p1 p2 k3)");
          }
          cc.model("pinhole-radtan");
          for (std::size_t i = 0; i < 5; ++i) p.push_back(i < d.size() ? d[i] : 0.0);
        }
        cc.params(p);
        cc.T_rig_cam().rotation().w(1.0);
        infos[parent(ch.topic)] = cc;
      }
      if (++scanned >= 2000) break;
    }
    // Camera indices of ROS image topics: sorted topic names.
    std::vector<std::string> image_topics;
    for (const auto& [id, ch] : reader_->channels()) {
      const Kind k = kind_of(ch, reader_->schemas());
      if (k == Kind::RosImage || k == Kind::RosCompressed) image_topics.push_back(ch.topic);
    }
    std::sort(image_topics.begin(), image_topics.end());
    for (const auto& t : image_topics) camera_of_topic_[t] = static_cast<int>(camera_of_topic_.size());
    if (!calibration_ && !image_topics.empty()) {
      msg::RigCalibration rc;
      rc.rig_name("ros2");
      for (const auto& t : image_topics) {
        std::string found;
        for (const auto& [ns, cc] : infos) {
          if (!ns.empty() && t.rfind(ns + "/", 0) == 0 && ns.size() > found.size()) found = ns;
        }
        msg::CameraCalibration cc;
        if (!found.empty()) {
          cc = infos[found];
        } else {
          warn(reader_->path() + ": no CameraInfo for " + t +
               " in the first messages; its calibration is unknown (placeholder pinhole, width/height 0)");
          cc.model("pinhole-radtan");
          cc.params({1.0, 1.0, 0.0, 0.0, 0, 0, 0, 0, 0});
          cc.width(1);
          cc.height(1);
          cc.T_rig_cam().rotation().w(1.0);
        }
        cc.name(t);
        if (auto T = rig_pose(statics, tf_static_messages, frame_of_topic, t, "T_rig_cam"))
          cc.T_rig_cam(msg::to_msg(*T));
        rc.cameras().push_back(cc);
      }
      // The LiDAR: the first point-cloud topic (by name) whose frame /tf_static places in the rig.
      std::vector<std::string> cloud_topics;
      for (const auto& [id, ch] : reader_->channels())
        if (kind_of(ch, reader_->schemas()) == Kind::RosCloud) cloud_topics.push_back(ch.topic);
      std::sort(cloud_topics.begin(), cloud_topics.end());
      std::string lidar_source;
      if (!cloud_topics.empty()) {
        const std::string& t = cloud_topics.front();
        if (auto T = rig_pose(statics, tf_static_messages, frame_of_topic, t, "T_rig_lidar")) {
          rc.has_lidar(true);
          rc.lidar().name(frame_of_topic[t]);
          rc.lidar().T_rig_lidar(msg::to_msg(*T));
          lidar_source = reader_->path() + ": /tf_static '" + options_.ros2_rig_frame + "' -> '" +
                         frame_of_topic[t] + "' (" + t + ")";
        }
      }
      auto rig = msg::from_msg(rc, reader_->path());
      if (rig) {
        calibration_ = CalibrationEvent{std::move(*rig), "ros2",
                                        reader_->path() + ": CameraInfo" +
                                            (tf_static_messages ? std::string(", /tf_static") : ""),
                                        "tf frame '" + options_.ros2_rig_frame + "'", lidar_source};
      } else {
        warn(rig.message());
      }
    }
    if (!calibration_) warn(reader_->path() + ": no calibration found (no " +
                            std::string("omnislam/rig/calibration message, no CameraInfo)"));
    reader_->rewind();
    return {};
  }

  Status rewind() override {
    reader_->rewind();
    calibration_sent_ = false;
    window_.clear();
    pending_calibration_.reset();
    eof_ = false;
    emitted_any_ = false;
    last_emitted_ = 0;
    return {};
  }

  Result<std::optional<Event>> next() override {
    if (!calibration_sent_) {
      calibration_sent_ = true;
      if (calibration_) return std::optional<Event>(*calibration_);
    }
    // Files hold messages in arrival order; a small reorder window gives
    // stamp order across sensors (calibration changes are not reordered).
    while (!eof_ && window_.size() < kReorderWindow) {
      auto m = reader_->next();
      if (!m) return m.error();
      if (!*m) {
        eof_ = true;
        break;
      }
      if (auto e = convert(**m)) {
        if (std::holds_alternative<CalibrationEvent>(*e)) {
          if (window_.empty()) return std::optional<Event>(std::move(*e));
          pending_calibration_ = std::move(*e);
          break;
        }
        const TimeNs t = event_stamp(*e);
        const int rank = std::holds_alternative<ImageEvent>(*e) ? std::get<ImageEvent>(*e).camera_index : 1 << 30;
        window_.emplace(std::make_tuple(t, rank, order_++), std::move(*e));
      }
    }
    if (window_.empty()) {
      if (pending_calibration_) {
        Event c = std::move(*pending_calibration_);
        pending_calibration_.reset();
        return std::optional<Event>(std::move(c));
      }
      return std::optional<Event>();
    }
    auto first = window_.begin();
    Event e = std::move(first->second);
    window_.erase(first);
    const TimeNs t = event_stamp(e);
    if (emitted_any_ && t < last_emitted_) {
      warn(reader_->path() + ": a message stamped " + std::to_string(t) + " comes more than " +
           std::to_string(kReorderWindow) + " messages after one stamped " + std::to_string(last_emitted_) +
           " (not in time order); delivered late");
    }
    emitted_any_ = true;
    last_emitted_ = std::max(last_emitted_, t);
    return std::optional<Event>(std::move(e));
  }

 private:
  std::optional<Event> convert(const mcap::Message& m) {
    const auto& ch = reader_->channels().at(m.channel_id);
    const std::string where = reader_->path() + ": " + ch.topic + " message " + std::to_string(m.sequence);
    switch (kind_of(ch, reader_->schemas())) {
      case Kind::Calibration: {
        if (m.data == calibration_bytes_) return std::nullopt;  // the one already delivered
        auto cal = msg::decode<msg::RigCalibration>(m.data, where);
        if (!cal) return warn_none(cal.message());
        auto rig = msg::from_msg(*cal, where);
        if (!rig) return warn_none(rig.message());
        calibration_bytes_ = m.data;
        return Event(CalibrationEvent{std::move(*rig), cal->rig_name().to_string(), where, {}, {}});
      }
      case Kind::Image: {
        auto im = msg::decode<msg::Image>(m.data, where);
        if (!im) return warn_none(im.message());
        ImageEvent e;
        e.camera_index = static_cast<int>(im->camera_index());
        e.stamp_ns = im->trace().exposure_ns();
        e.encoding = im->encoding().to_string();
        e.width = im->width();
        e.height = im->height();
        e.step = im->step();
        e.data = std::move(im->data());
        e.source = where;
        return check_image(std::move(e));
      }
      case Kind::Scan: {
        auto pc = msg::decode<msg::PointCloud>(m.data, where);
        if (!pc) return warn_none(pc.message());
        ScanEvent s;
        s.stamp_ns = pc->trace().exposure_ns();
        s.sensor_name = pc->sensor_name().to_string();
        s.xyz = std::move(pc->xyz());
        s.intensity = std::move(pc->intensity());
        s.ring = std::move(pc->ring());
        s.time_offset_ns = std::move(pc->time_offset_ns());
        s.source = where;
        if (s.xyz.size() != 3ull * pc->num_points()) {
          return warn_none(where + ": xyz holds " + std::to_string(s.xyz.size()) +
                           " values for num_points " + std::to_string(pc->num_points()) + "; skipped");
        }
        return Event(std::move(s));
      }
      case Kind::RosImage: {
        auto im = decode_ros<ros2::Image>(m, where);
        if (!im) return warn_none(im.message() + "; skipped");
        auto e = image_event(*im, where);
        if (!e) return warn_none(e.message() + "; skipped");
        e->camera_index = camera_of_topic_.count(ch.topic) ? camera_of_topic_[ch.topic] : 0;
        return check_image(std::move(*e));
      }
      case Kind::RosCompressed: {
        auto im = decode_ros<ros2::CompressedImage>(m, where);
        if (!im) return warn_none(im.message() + "; skipped");
        auto e = image_event(*im, where);
        if (!e) return warn_none(e.message() + "; skipped");
        e->camera_index = camera_of_topic_.count(ch.topic) ? camera_of_topic_[ch.topic] : 0;
        return check_image(std::move(*e));
      }
      case Kind::RosCloud: {
        auto pc = decode_ros<ros2::PointCloud2>(m, where);
        if (!pc) return warn_none(pc.message() + "; skipped");
        auto s = scan_event(*pc, where);
        if (!s) return warn_none(s.message() + "; skipped");
        if (calibration_ && calibration_->rig.lidar) s->sensor_name = calibration_->rig.lidar->name;
        return Event(std::move(*s));
      }
      default:
        return std::nullopt;
    }
  }

  // T_rig_sensor for `topic` from /tf_static: the rig frame to the frame_id
  // of the topic's first message; a warning (and nullopt: identity for a
  // camera, no LiDAR) when the bag does not say.
  std::optional<Eigen::Isometry3d> rig_pose(const TfTree& statics, std::size_t tf_static_messages,
                                            const std::map<std::string, std::string>& frame_of_topic,
                                            const std::string& topic, const std::string& what) {
    const std::string& rig_frame = options_.ros2_rig_frame;
    const bool camera = what == "T_rig_cam";
    const std::string otherwise = camera ? what + " is the identity" : "the LiDAR is not in the calibration";
    auto f = frame_of_topic.find(topic);
    if (f == frame_of_topic.end() || f->second.empty()) {
      warn(reader_->path() + ": " + topic + ": no header.frame_id in its first message; " + otherwise);
      return std::nullopt;
    }
    if (f->second == TfTree::frame(rig_frame)) return Eigen::Isometry3d::Identity();
    if (!tf_static_messages) {
      warn(reader_->path() + ": no /tf_static in the first messages (ROS 2 bag): " + topic + " (frame '" +
           f->second + "'): " + otherwise);
      return std::nullopt;
    }
    auto T = statics.lookup(rig_frame, f->second);
    if (!T) {
      warn(reader_->path() + ": /tf_static has no transforms from the rig frame '" + rig_frame +
           "' to '" + f->second + "' (frame of " + topic + "): " + otherwise);
    }
    return T;
  }

  std::optional<Event> check_image(ImageEvent e) {
    if (calibration_) {
      const auto& cams = calibration_->rig.cameras;
      if (e.camera_index < 0 || e.camera_index >= static_cast<int>(cams.size())) {
        return warn_none(e.source + ": camera index " + std::to_string(e.camera_index) +
                         " is not in the calibration (" + std::to_string(cams.size()) + " cameras); skipped");
      }
      const auto& cam = cams[e.camera_index].camera;
      if (e.width != 0 && cam.width() > 1 &&
          (static_cast<int>(e.width) != cam.width() || static_cast<int>(e.height) != cam.height())) {
        warn(e.source + ": image is " + std::to_string(e.width) + "x" + std::to_string(e.height) +
             " but the calibration of " + cams[e.camera_index].name + " says " +
             std::to_string(cam.width()) + "x" + std::to_string(cam.height()) + "; delivered as it is");
      }
    }
    return Event(std::move(e));
  }

  std::optional<Event> warn_none(const std::string& w) {
    warn(w);
    return std::nullopt;
  }

  std::unique_ptr<mcap::Reader> reader_;
  std::optional<CalibrationEvent> calibration_;
  std::vector<std::uint8_t> calibration_bytes_;
  bool calibration_sent_ = false;
  std::map<std::string, int> camera_of_topic_;
  static constexpr std::size_t kReorderWindow = 16;
  std::map<std::tuple<TimeNs, int, std::uint64_t>, Event> window_;
  std::optional<Event> pending_calibration_;
  std::uint64_t order_ = 0;
  bool eof_ = false;
  bool emitted_any_ = false;
  TimeNs last_emitted_ = 0;
};

}  // namespace

Result<std::unique_ptr<DatasetReader>> open_mcap(const std::string& path, DatasetOptions options) {
  // The MCAP reader's warnings (truncation, CRC, ...) go through the dataset's.
  mcap::ReaderOptions ro;
  auto target = std::make_shared<DatasetReader*>(nullptr);
  auto early = std::make_shared<std::vector<std::string>>();
  ro.on_warning = [target, early](const std::string& w) {
    if (*target) (*target)->warn(w); else early->push_back(w);
  };
  auto r = mcap::Reader::open(path, ro);
  if (!r) return r.error();
  auto ds = std::make_unique<McapDataset>(std::move(options), std::move(*r));
  *target = ds.get();
  for (const auto& w : *early) ds->warn(w);
  if (auto s = ds->prepare(); !s) return s.error();
  return std::unique_ptr<DatasetReader>(std::move(ds));
}

}  // namespace omnislam::dataset
