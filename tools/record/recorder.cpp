#include "tools/record/recorder.hpp"

#include "common/core/log.hpp"
#include "common/core/time.hpp"
#include "common/transport/frame_ack.hpp"
#include "common/transport/topic_registry.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::record {

Status RecorderConfig::validate() const {
  if (output.empty()) return fail("output: an .mcap file is required");
  if (ack_after != "image" && ack_after != "features" && ack_after != "depth" && ack_after != "pose")
    return fail("ack_after: must be image, features, depth or pose, got '" + ack_after + "'");
  if (cameras < 1 || cameras > 32) return fail("cameras: must be 1..32, got " + std::to_string(cameras));
  for (const auto& t : topics) {
    if (!topics::find_topic(t)) return fail("topics: '" + t + "' is not an omnislam topic (see docs/topics.md)");
  }
  for (const auto& e : exclude) {
    bool known = false;
    for (const auto& t : topics::known_topics()) known = known || t.pattern == e || topics::topic_matches(e, t.pattern) ||
                                                     topics::topic_matches(t.pattern, e);
    if (!known) return fail("exclude: '" + e + "' matches no omnislam topic (patterns like omnislam/cam/<i>/image)");
  }
  return mcap.validate();
}

Result<std::unique_ptr<Recorder>> Recorder::create(transport::Participant& participant, RecorderConfig config) {
  if (auto s = config.validate(); !s) return s.error();
  auto r = std::unique_ptr<Recorder>(new Recorder(std::move(config)));
  auto w = dataset::ContractMcapWriter::open(r->config_.output, r->config_.mcap);
  if (!w) return w.error();
  r->writer_ = std::move(*w);
  std::vector<std::string> names = r->config_.topics;
  if (names.empty()) {
    for (const auto& t : topics::known_topics()) {
      const auto at = t.pattern.find("<i>");
      if (at == std::string::npos) {
        names.push_back(t.pattern);
        continue;
      }
      for (int i = 0; i < r->config_.cameras; ++i) {
        names.push_back(t.pattern.substr(0, at) + std::to_string(i) + t.pattern.substr(at + 3));
      }
    }
  }
  std::erase_if(names, [&](const std::string& n) {
    for (const auto& e : r->config_.exclude)
      if (topics::topic_matches(e, n)) return true;
    return false;
  });
  if (names.empty()) return fail("no topic left to record after --exclude");
  if (r->config_.ack) {
    auto p = transport::Publisher<msg::FrameAck>::create(participant, r->config_.ack_topic,
                                                         transport::frame_ack_qos());
    if (!p) return p.error();
    r->ack_pub_ = std::move(*p);
    // Our own acknowledgements are not recorded (they would be recorded late).
    std::erase(names, r->config_.ack_topic);
  }
  Recorder* self = r.get();
  for (const auto& name : names) {
    const auto info = topics::find_topic(name);
    std::string profile = info->qos_profile;
    if (!r->config_.qos.empty() && profile != "calibration" && profile != "health") profile = r->config_.qos;
    auto qos = participant.qos().get(profile);
    if (!qos) return qos.error().context(name);
    const std::string type = info->type_name;
    auto reader = participant.create_reader(name, type, *qos, [self, name, type](transport::RawSample&& s) {
      self->on_sample(name, type, std::move(s));
    });
    if (!reader) return reader.error();
    r->readers_.push_back(std::move(*reader));
    r->topic_names_.push_back(name);
  }
  return r;
}

Recorder::~Recorder() { (void)close(); }

void Recorder::on_sample(const std::string& topic, const std::string& type, transport::RawSample&& s) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return;
  const TimeNs now = now_ns();
  const auto publish = s.source_timestamp_ns > 0 ? static_cast<std::uint64_t>(s.source_timestamp_ns)
                                                 : static_cast<std::uint64_t>(now);
  if (auto st = writer_->write_cdr(topic, type, s.cdr, static_cast<std::uint64_t>(now), publish); !st) {
    // The first failure is reported (a full disk would otherwise log every
    // sample); the file keeps every chunk written before it.
    if (stats_.write_errors++ == 0) {
      stats_.first_write_error = st.message();
      log().error("{}; the file keeps what was written before; further write errors are only counted",
                  st.message());
    }
    return;
  }
  ++stats_.messages;
  stats_.bytes += s.cdr.size();
  ++stats_.per_topic[topic];
  if (type == msg::type_name_v<msg::RigCalibration>) {
    if (auto cal = msg::decode<msg::RigCalibration>(s.cdr, topic)) num_cameras_ = cal->cameras().size();
  }
  if (!ack_pub_) return;
  auto item = [&](const auto& m) { on_frame_item(m.trace().frame_seq(), m.trace().exposure_ns(), m.camera_index()); };
  if (config_.ack_after == "image" && type == msg::type_name_v<msg::Image>) {
    if (auto m = msg::decode<msg::Image>(s.cdr, topic)) item(*m);
  } else if (config_.ack_after == "features" && type == msg::type_name_v<msg::FeatureSet>) {
    if (auto m = msg::decode<msg::FeatureSet>(s.cdr, topic)) item(*m);
  } else if (config_.ack_after == "depth" && type == msg::type_name_v<msg::DepthSet>) {
    if (auto m = msg::decode<msg::DepthSet>(s.cdr, topic)) item(*m);
  } else if (config_.ack_after == "pose" && type == msg::type_name_v<msg::RigPose>) {
    // One RigPose per rig frame: the frame is complete once it is written.
    if (auto m = msg::decode<msg::RigPose>(s.cdr, topic)) on_frame_done(m->trace().frame_seq(), m->trace().exposure_ns());
  }
}

void Recorder::on_frame_done(std::uint64_t f, std::int64_t exposure_ns) {
  msg::FrameAck a;
  a.service(config_.ack_service);
  a.exposure_ns(exposure_ns);
  a.frame_seq(f);
  a.stamp_ns(now_ns());
  if (auto s = ack_pub_->publish(a); !s) log().warn("{}", s.message());
  ++stats_.acks;
}

void Recorder::on_frame_item(std::uint64_t f, std::int64_t exposure_ns, std::uint32_t camera) {
  frames_[f].insert(camera);
  frame_stamp_[f] = exposure_ns;
  // A frame is complete when every camera of the rig was written, or when a
  // later frame begins (its missing items will not come: the items of one
  // camera arrive in order).
  std::vector<std::uint64_t> done;
  for (const auto& [frame, cams] : frames_) {
    if ((num_cameras_ > 0 && cams.size() >= num_cameras_) || frame < f) done.push_back(frame);
  }
  for (std::uint64_t frame : done) {
    msg::FrameAck a;
    a.service(config_.ack_service);
    a.exposure_ns(frame_stamp_[frame]);
    a.frame_seq(frame);
    a.stamp_ns(now_ns());
    if (auto s = ack_pub_->publish(a); !s) log().warn("{}", s.message());
    ++stats_.acks;
    frames_.erase(frame);
    frame_stamp_.erase(frame);
  }
}

Status Recorder::close() {
  readers_.clear();  // no callback runs after this
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return {};
  closed_ = true;
  if (!writer_) return {};  // create() failed before the file was open (measured: a segfault here)
  return writer_->close();
}

RecorderStats Recorder::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

RecorderStats Recorder::flush() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!closed_ && writer_) {
    // A failing disk: reported (and counted) once, as a failed message write is.
    if (auto st = writer_->raw().flush_chunk(); !st && stats_.write_errors == 0) {
      ++stats_.write_errors;
      stats_.first_write_error = st.message();
      log().error("{}; the file keeps what was written before; further write errors are only counted",
                  st.message());
    }
  }
  return stats_;
}

}  // namespace omnislam::record
