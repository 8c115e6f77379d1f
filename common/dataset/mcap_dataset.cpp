// MCAP files as datasets: ours (omgidl schemas, omnislam topics) and ROS 2
// bags (ros2msg/ros2idl schemas, CDR): sensor_msgs/msg/Image,
// CompressedImage, PointCloud2 and CameraInfo.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <tuple>

#include "common/dataset/dataset.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/rig_calibration.hpp"

namespace omnislam::dataset {
namespace {

// ---- a minimal CDR reader for ROS 2 messages (XCDR1, either endianness) ----
class RosCdr {
 public:
  explicit RosCdr(std::span<const std::uint8_t> b) : b_(b) {
    ok_ = b.size() >= 4 && b[0] == 0 && (b[1] == 0 || b[1] == 1);
    little_ = ok_ && b[1] == 1;
    pos_ = 4;
  }
  bool ok() const { return ok_; }
  template <class T>
  T get() {
    T v{};
    align(sizeof(T));
    if (!need(sizeof(T))) return v;
    std::uint8_t tmp[sizeof(T)];
    std::memcpy(tmp, b_.data() + pos_, sizeof(T));
    if (!little_) std::reverse(tmp, tmp + sizeof(T));
    std::memcpy(&v, tmp, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = get<std::uint32_t>();
    if (!need(n)) return {};
    std::string s(reinterpret_cast<const char*>(b_.data() + pos_), n ? n - 1 : 0);  // NUL included in n
    pos_ += n;
    return s;
  }
  std::vector<std::uint8_t> bytes() {
    const auto n = get<std::uint32_t>();
    if (!need(n)) return {};
    std::vector<std::uint8_t> v(b_.begin() + pos_, b_.begin() + pos_ + n);
    pos_ += n;
    return v;
  }
  std::vector<double> doubles(std::size_t n) {
    std::vector<double> v(n);
    for (auto& x : v) x = get<double>();
    return v;
  }
  TimeNs header_stamp() {
    const auto sec = get<std::int32_t>();
    const auto nsec = get<std::uint32_t>();
    (void)str();  // frame_id
    return static_cast<TimeNs>(sec) * 1'000'000'000 + nsec;
  }

 private:
  void align(std::size_t n) {
    const std::size_t rel = pos_ - 4;
    if (rel % n) pos_ += n - rel % n;
  }
  bool need(std::size_t n) {
    if (pos_ > b_.size() || n > b_.size() - pos_) {
      ok_ = false;
      pos_ = b_.size();
      return false;
    }
    return true;
  }
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
  bool ok_ = false;
  bool little_ = true;
};

enum class Kind { Ignore, Calibration, Image, Scan, RosImage, RosCompressed, RosCloud, RosInfo };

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
      if (k == Kind::RosInfo && !infos.count(parent(ch.topic))) {
        RosCdr c((*m)->data);
        c.header_stamp();
        msg::CameraCalibration cc;
        const auto h = c.get<std::uint32_t>(), w = c.get<std::uint32_t>();
        const std::string dm = c.str();
        const auto nd = c.get<std::uint32_t>();
        const auto d = c.doubles(std::min<std::uint32_t>(nd, 64));
        const auto K = c.doubles(9);
        if (!c.ok()) {
          warn(reader_->path() + ": " + ch.topic + ": malformed CameraInfo; skipped");
          continue;
        }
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
        rc.cameras().push_back(cc);
      }
      auto rig = msg::from_msg(rc, reader_->path());
      if (rig) {
        calibration_ = CalibrationEvent{std::move(*rig), "ros2", reader_->path() + ": CameraInfo", {}, {}};
        warn(reader_->path() + ": ROS 2 bag: camera poses in the rig (tf) are not read; "
                               "T_rig_cam is the identity for every camera");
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
        RosCdr c(m.data);
        ImageEvent e;
        e.stamp_ns = c.header_stamp();
        e.height = c.get<std::uint32_t>();
        e.width = c.get<std::uint32_t>();
        e.encoding = c.str();
        (void)c.get<std::uint8_t>();  // is_bigendian
        e.step = c.get<std::uint32_t>();
        e.data = c.bytes();
        if (!c.ok()) return warn_none(where + ": malformed sensor_msgs/msg/Image CDR; skipped");
        if (e.encoding == "8UC1") e.encoding = "mono8";
        if (e.encoding == "8UC3") e.encoding = "bgr8";
        if (e.encoding != "mono8" && e.encoding != "rgb8" && e.encoding != "bgr8" &&
            e.encoding != "mono16") {
          return warn_none(where + ": image encoding '" + e.encoding + "' is not supported; skipped");
        }
        if (static_cast<std::uint64_t>(e.step) * e.height != e.data.size()) {
          return warn_none(where + ": step " + std::to_string(e.step) + " x height " +
                           std::to_string(e.height) + " != " + std::to_string(e.data.size()) +
                           " data bytes; skipped");
        }
        e.camera_index = camera_of_topic_.count(ch.topic) ? camera_of_topic_[ch.topic] : 0;
        e.source = where;
        return check_image(std::move(e));
      }
      case Kind::RosCompressed: {
        RosCdr c(m.data);
        ImageEvent e;
        e.stamp_ns = c.header_stamp();
        const std::string format = c.str();
        e.data = c.bytes();
        if (!c.ok()) return warn_none(where + ": malformed sensor_msgs/msg/CompressedImage CDR; skipped");
        if (auto sz = png_size(e.data)) {
          e.encoding = "png";
          e.width = sz->first;
          e.height = sz->second;
        } else if (e.data.size() > 2 && e.data[0] == 0xFF && e.data[1] == 0xD8) {
          e.encoding = "jpeg";
        } else {
          return warn_none(where + ": compressed image format '" + format + "' is not png or jpeg; skipped");
        }
        e.camera_index = camera_of_topic_.count(ch.topic) ? camera_of_topic_[ch.topic] : 0;
        e.source = where;
        return check_image(std::move(e));
      }
      case Kind::RosCloud:
        return ros_cloud(m, where);
      default:
        return std::nullopt;
    }
  }

  std::optional<Event> ros_cloud(const mcap::Message& m, const std::string& where) {
    RosCdr c(m.data);
    ScanEvent s;
    s.stamp_ns = c.header_stamp();
    const auto height = c.get<std::uint32_t>(), width = c.get<std::uint32_t>();
    struct Field {
      std::string name;
      std::uint32_t offset;
      std::uint8_t datatype;
    };
    std::vector<Field> fields(std::min<std::uint32_t>(c.get<std::uint32_t>(), 64));
    for (auto& f : fields) {
      f.name = c.str();
      f.offset = c.get<std::uint32_t>();
      f.datatype = c.get<std::uint8_t>();
      (void)c.get<std::uint32_t>();  // count
    }
    const bool big = c.get<std::uint8_t>() != 0;
    const auto point_step = c.get<std::uint32_t>();
    (void)c.get<std::uint32_t>();  // row_step
    const auto data = c.bytes();
    if (!c.ok()) return warn_none(where + ": malformed sensor_msgs/msg/PointCloud2 CDR; skipped");
    if (big) return warn_none(where + ": big-endian point data is not supported; skipped");
    const std::uint64_t n = static_cast<std::uint64_t>(height) * width;
    // n > size / step, not n * step > size: height x width x point_step of a
    // damaged message overflows 64 bits and passed the check.
    if (point_step == 0 || n > data.size() / point_step) {
      return warn_none(where + ": " + std::to_string(n) + " points of " + std::to_string(point_step) +
                       " bytes do not fit in " + std::to_string(data.size()) + " data bytes; skipped");
    }
    static const int kSize[9] = {0, 1, 1, 2, 2, 4, 4, 4, 8};
    auto find = [&](std::initializer_list<const char*> names) -> const Field* {
      for (const char* nm : names)
        for (const auto& f : fields)
          if (f.name == nm && f.datatype >= 1 && f.datatype <= 8 && f.offset + kSize[f.datatype] <= point_step)
            return &f;
      return nullptr;
    };
    auto value = [&](const Field& f, std::size_t k) -> double {
      const std::uint8_t* p = data.data() + k * point_step + f.offset;
      switch (f.datatype) {
        case 1: return static_cast<std::int8_t>(*p);
        case 2: return *p;
        case 3: { std::int16_t v; std::memcpy(&v, p, 2); return v; }
        case 4: { std::uint16_t v; std::memcpy(&v, p, 2); return v; }
        case 5: { std::int32_t v; std::memcpy(&v, p, 4); return v; }
        case 6: { std::uint32_t v; std::memcpy(&v, p, 4); return v; }
        case 7: { float v; std::memcpy(&v, p, 4); return v; }
        default: { double v; std::memcpy(&v, p, 8); return v; }
      }
    };
    const Field *x = find({"x"}), *y = find({"y"}), *z = find({"z"});
    if (!x || !y || !z) return warn_none(where + ": PointCloud2 without x, y, z fields; skipped");
    const Field* in = find({"intensity", "reflectivity"});
    const Field* ring = find({"ring"});
    const Field* t_rel_s = find({"time"});        // float seconds since the sweep start (Velodyne)
    const Field* t_rel_ns = find({"t"});          // uint32 ns since the sweep start (Ouster)
    const Field* t_abs_s = find({"timestamp"});   // float64 absolute seconds (Hesai, Livox)
    s.xyz.resize(3 * n);
    if (in) s.intensity.resize(n);
    if (ring) s.ring.resize(n);
    if (t_rel_s || t_rel_ns || t_abs_s) s.time_offset_ns.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      s.xyz[3 * k] = static_cast<float>(value(*x, k));
      s.xyz[3 * k + 1] = static_cast<float>(value(*y, k));
      s.xyz[3 * k + 2] = static_cast<float>(value(*z, k));
      if (in) s.intensity[k] = static_cast<float>(value(*in, k));
      if (ring) s.ring[k] = static_cast<std::uint16_t>(value(*ring, k));
      if (t_rel_s) s.time_offset_ns[k] = static_cast<std::int32_t>(std::llround(value(*t_rel_s, k) * 1e9));
      else if (t_rel_ns) s.time_offset_ns[k] = static_cast<std::int32_t>(value(*t_rel_ns, k));
      else if (t_abs_s) s.time_offset_ns[k] = static_cast<std::int32_t>(std::llround(value(*t_abs_s, k) * 1e9 - static_cast<double>(s.stamp_ns)));
    }
    s.source = where;
    return Event(std::move(s));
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
