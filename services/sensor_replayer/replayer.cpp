#include "services/sensor_replayer/replayer.hpp"

#include "common/core/memory.hpp"
#include "services/sensor_replayer/image_wire.hpp"

#include <cstdio>
#include <cstring>
#include <thread>


#include "common/core/log.hpp"
#include "common/dataset/convert.hpp"
#include "common/msg/rig_calibration.hpp"
#include "common/msg/trace.hpp"
#include "common/transport/frame_ack.hpp"
#include "common/transport/service.hpp"
#include "common/transport/topics.hpp"

namespace omnislam::replay {

using namespace std::chrono_literals;

Status ReplayerConfig::validate() const {
  if (input.empty()) return fail("input: a dataset folder or MCAP file is required");
  if (!(speed > 0)) return fail("speed: must be > 0, got " + std::to_string(speed));
  if (ack_count < 1) return fail("ack_count: must be >= 1, got " + std::to_string(ack_count));
  if (ack_source != "ack" && ack_source != "pose") {
    return fail("ack_source: '" + ack_source + "' is not 'ack' or 'pose'");
  }
  if (!(ack_timeout_s > 0)) return fail("ack_timeout_s: must be > 0");
  if (image_encoding != "raw" && image_encoding != "png") {
    return fail("image_encoding: '" + image_encoding + "' is not 'raw' or 'png'");
  }
  if (start_s < 0) return fail("start_s: must be >= 0");
  if (end_s < 0 || (end_s > 0 && end_s <= start_s)) return fail("end_s: must be 0 (to the end) or > start_s");
  if (wait_timeout_s < 0) return fail("wait_timeout_s: must be >= 0");
  if (read_ahead < 1) return fail("read_ahead: must be >= 1, got " + std::to_string(read_ahead));
  if (decode_threads < 1) return fail("decode_threads: must be >= 1, got " + std::to_string(decode_threads));
  if (max_in_flight < 0) return fail("max_in_flight: must be >= 0 (0 = never skip), got " + std::to_string(max_in_flight));
  if (!(admission_timeout_s > 0)) return fail("admission_timeout_s: must be > 0");
  if (!(match_settle_s >= 0 && match_settle_s <= 10)) return fail("match_settle_s: must be in [0, 10] s");
  return {};
}

Result<std::unique_ptr<Replayer>> Replayer::create(transport::Participant& participant,
                                                   ReplayerConfig config,
                                                   transport::HealthReporter* health) {
  if (auto s = config.validate(); !s) return s.error();
  if (config.sensor_qos.empty()) config.sensor_qos = config.lockstep ? "stream" : "sensor";
  if (auto q = participant.qos().get(config.sensor_qos); !q) return q.error().context("sensor_qos");
  if (config.wait_readers < 0) config.wait_readers = config.lockstep ? 1 : 0;
  auto r = std::unique_ptr<Replayer>(new Replayer(participant, std::move(config), health));
  auto in = dataset::open_dataset(r->config_.input);
  if (!in) return in.error();
  if (!r->config_.dropouts.empty()) {
    in = dataset::with_dropouts(std::move(*in), r->config_.dropouts);
    if (!in) return in.error();
  }
  auto pf = dataset::PrefetchReader::create(
      std::move(*in), wire_prefetch_options(r->config_.image_encoding, r->config_.read_ahead, r->config_.decode_threads));
  if (!pf) return pf.error();
  r->input_ = std::move(*pf);
  if (!r->config_.lockstep && r->config_.max_in_flight > 0) {
    Replayer* self = r.get();
    transport::Subscriber<msg::RigPose>::Options o;
    o.on_message = [self](msg::RigPose&& p) { self->on_ack("pose", p.trace().frame_seq()); };
    auto s = transport::Subscriber<msg::RigPose>::create(participant, topics::kRigPose, "state", o);
    if (!s) return s.error();
    r->pose_sub_ = std::move(*s);
  }
  if (r->config_.lockstep) {
    Replayer* self = r.get();
    if (r->config_.ack_source == "ack") {
      transport::Subscriber<msg::FrameAck>::Options o;
      o.on_message = [self](msg::FrameAck&& a) { self->on_ack(a.service().to_string(), a.frame_seq()); };
      auto s = transport::Subscriber<msg::FrameAck>::create(participant, r->config_.ack_topic,
                                                            transport::frame_ack_qos(), o);
      if (!s) return s.error();
      r->ack_sub_ = std::move(*s);
    } else {
      transport::Subscriber<msg::RigPose>::Options o;
      o.on_message = [self](msg::RigPose&& p) { self->on_ack("pose", p.trace().frame_seq()); };
      auto s = transport::Subscriber<msg::RigPose>::create(participant, topics::kRigPose, "state", o);
      if (!s) return s.error();
      r->pose_sub_ = std::move(*s);
    }
  }
  return r;
}

Replayer::Replayer(transport::Participant& p, ReplayerConfig c, transport::HealthReporter* h)
    : participant_(p), config_(std::move(c)), health_(h) {}

Replayer::~Replayer() {
  ack_sub_.reset();
  pose_sub_.reset();
}

void Replayer::set_paused(bool paused) {
  paused_ = paused;
  log().info("replay {}", paused ? "paused" : "resumed");
}

ReplayerStats Replayer::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void Replayer::on_ack(const std::string& service, std::uint64_t frame) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = acked_.find(service);
    if (it == acked_.end() || it->second < frame) {
      acked_[service] = frame;
      if (service == "pose") posed_steady_ns_ = steady_now_ns();  // live admission: when the newest pose came
    }
  }
  cv_.notify_all();
}

bool Replayer::admit_frame(std::uint64_t frame) {
  if (config_.lockstep || config_.max_in_flight <= 0) return true;
  std::unique_lock<std::mutex> lock(mutex_);
  // No pose yet, or none lately: nothing to go by (the pipeline is starting,
  // or the optimiser is gone) — publish.
  const auto posed_it = acked_.find("pose");
  if (posed_it == acked_.end() || steady_now_ns() - posed_steady_ns_ > s_to_ns(config_.admission_timeout_s)) {
    in_flight_.push_back(frame);
    return true;
  }
  const std::uint64_t posed = posed_it->second;  // the newest frame posed
  while (!in_flight_.empty() && in_flight_.front() <= posed) in_flight_.pop_front();
  const std::uint64_t in_flight = in_flight_.size();
  if (in_flight < static_cast<std::uint64_t>(config_.max_in_flight)) {
    in_flight_.push_back(frame);
    return true;
  }
  const std::uint64_t skipped = ++stats_.frames_skipped;
  lock.unlock();
  const std::string m = "frame " + std::to_string(frame) + " skipped at the input: " + std::to_string(in_flight) +
                        " frames published and not yet posed (max_in_flight " + std::to_string(config_.max_in_flight) +
                        ", newest pose for frame " + std::to_string(posed) + "); the pipeline cannot keep up (" +
                        std::to_string(skipped) + " skipped so far)";
  if (health_) {
    health_->add("frames_skipped");
    // One warning per power of two: a machine that cannot keep up is said once, not 6 times a second.
    if ((skipped & (skipped - 1)) == 0) health_->report_error(m);
  } else if ((skipped & (skipped - 1)) == 0) {
    log().warn("{}", m);
  }
  return false;
}

bool Replayer::wait_ack(std::uint64_t frame, TimeNs exposure_ns) {
  std::unique_lock<std::mutex> lock(mutex_);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(config_.ack_timeout_s * 1000));
  // A service that acknowledged a later frame is done with this one too.
  auto count = [&] {
    std::size_t n = 0;
    for (const auto& [service, last] : acked_) n += last >= frame ? 1 : 0;
    return n;
  };
  bool ok = false;
  while (!transport::stop_requested()) {
    if (count() >= static_cast<std::size_t>(config_.ack_count)) {
      ok = true;
      break;
    }
    if (cv_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + 50ms)) ==
            std::cv_status::timeout &&
        std::chrono::steady_clock::now() >= deadline)
      break;
  }
  const std::size_t got = count();
  if (!ok && !transport::stop_requested()) {
    ++stats_.ack_timeouts;
    lock.unlock();
    const std::string m = "frame " + std::to_string(frame) + " (exposure " + std::to_string(exposure_ns) +
                          " ns): " + std::to_string(got) + " of " + std::to_string(config_.ack_count) +
                          " acknowledgements on " +
                          (config_.ack_source == "ack" ? config_.ack_topic : std::string(topics::kRigPose)) +
                          " within " + std::to_string(config_.ack_timeout_s) + " s; going on";
    if (health_) {
      health_->add("ack_timeouts");
      health_->report_error(m);
    } else {
      log().warn("{}", m);
    }
  }
  return ok;
}

Status Replayer::setup(const dataset::CalibrationEvent& cal) {
  auto cp = transport::Publisher<msg::RigCalibration>::create(participant_, topics::kRigCalibration, "calibration");
  if (!cp) return cp.error();
  calibration_pub_ = std::move(*cp);
  camera_names_.clear();
  for (std::size_t i = 0; i < cal.rig.cameras.size(); ++i) {
    camera_names_.push_back(cal.rig.cameras[i].name);
    auto p = transport::Publisher<msg::Image>::create(participant_, topics::camera_image(static_cast<int>(i)),
                                                      config_.sensor_qos);
    if (!p) return p.error();
    image_pubs_[static_cast<int>(i)] = std::move(*p);
  }
  if (cal.rig.lidar) {
    auto p = transport::Publisher<msg::PointCloud>::create(participant_, topics::kLidarScan, config_.sensor_qos);
    if (!p) return p.error();
    scan_pub_ = std::move(*p);
  }
  const auto m = msg::to_msg(cal.rig, cal.rig_name, now_ns());
  if (auto s = calibration_pub_->publish(m); !s) return s;
  ++stats_.calibrations;
  const auto timeout = std::chrono::milliseconds(static_cast<long>(config_.wait_timeout_s * 1000));
  // Volatile readers may miss the first samples while discovery completes:
  // wait for the readers (and in lockstep for the acknowledgers) first.
  if (config_.lockstep) {
    const int n = config_.ack_count;
    const bool ok = ack_sub_ ? ack_sub_->wait_for_writers(n, timeout) : pose_sub_->wait_for_writers(n, timeout);
    if (!ok) log().warn("lockstep: fewer than {} acknowledging writers matched within {} s", n, config_.wait_timeout_s);
    if (!calibration_pub_->wait_for_readers(n, timeout)) {
      log().warn("{}: fewer than {} readers within {} s", topics::kRigCalibration, n, config_.wait_timeout_s);
    }
    log().debug("waiting for the calibration to be acknowledged");
    (void)calibration_pub_->wait_for_acks(timeout);
    log().debug("calibration acknowledged");
  }
  if (config_.wait_readers > 0) {
    for (auto& [i, p] : image_pubs_) {
      if (!p->wait_for_readers(config_.wait_readers, timeout)) {
        log().warn("{}: fewer than {} readers within {} s; publishing anyway", topics::camera_image(i),
                   config_.wait_readers, config_.wait_timeout_s);
      }
    }
    if (scan_pub_ && !scan_pub_->wait_for_readers(config_.wait_readers, timeout)) {
      log().warn("{}: fewer than {} readers within {} s; publishing anyway", topics::kLidarScan,
                 config_.wait_readers, config_.wait_timeout_s);
    }
  }
  // Discovery is asymmetric: a writer may see a reader matched a few ms
  // before the reader has matched the writer, and a volatile reader drops
  // samples from a writer it has not matched yet (measured: with the images
  // decoded ahead, frame 0 went out at once and a Fast DDS recorder lost it
  // behind a Cyclone replayer, an ack timeout, in about half of the runs).
  if ((config_.lockstep || config_.wait_readers > 0) && config_.match_settle_s > 0)
    std::this_thread::sleep_for(std::chrono::nanoseconds(s_to_ns(config_.match_settle_s)));
  return {};
}

Status Replayer::publish_image(dataset::ImageEvent& im, const Status& decoded, std::uint64_t frame) {
  auto bad = [&](const std::string& why) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.bad_images;
    if (health_) {
      health_->add("bad_images");
      health_->report_error(im.source + ": " + why);
    } else {
      log().warn("{}: {}", im.source, why);
    }
    return Status{};
  };
  if (!decoded) return bad(decoded.message());
  auto it = image_pubs_.find(im.camera_index);
  if (it == image_pubs_.end()) return bad("camera " + std::to_string(im.camera_index) + " is not in the calibration; skipped");
  const std::string name = im.camera_index < static_cast<int>(camera_names_.size()) ? camera_names_[im.camera_index] : "";
  msg::Image m = dataset::to_msg(im, frame, image_seq_[im.camera_index]++, name);
  msg::add_stage(m.trace(), "replayer");
  if (auto s = it->second->publish(m); !s) return s;
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.images;
  if (health_) health_->add("images_out");
  return {};
}

Status Replayer::publish_scan(const dataset::ScanEvent& sc, std::uint64_t frame) {
  if (!scan_pub_) {
    auto p = transport::Publisher<msg::PointCloud>::create(participant_, topics::kLidarScan, config_.sensor_qos);
    if (!p) return p.error();
    scan_pub_ = std::move(*p);
  }
  msg::PointCloud m = dataset::to_msg(sc, frame, scan_seq_++);
  msg::add_stage(m.trace(), "replayer");
  if (auto s = scan_pub_->publish(m); !s) return s;
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.scans;
  if (health_) health_->add("scans_out");
  return {};
}

bool Replayer::pace(TimeNs stamp_ns) {
  if (!clock_started_) {
    clock_started_ = true;
    wall_start_ = steady_now_ns();
    data_start_ = stamp_ns;
  }
  while (!transport::stop_requested()) {
    if (paused_) {
      const TimeNs t = steady_now_ns();
      std::this_thread::sleep_for(20ms);
      wall_start_ += steady_now_ns() - t;  // the pause does not count
      continue;
    }
    const TimeNs target = wall_start_ + static_cast<TimeNs>((stamp_ns - data_start_) / config_.speed);
    const TimeNs now = steady_now_ns();
    if (now >= target) return true;
    std::this_thread::sleep_for(std::chrono::nanoseconds(std::min<TimeNs>(target - now, 20'000'000)));
  }
  return false;
}

void Replayer::progress(bool force) {
  if (config_.progress_period_s <= 0) return;
  const TimeNs now = steady_now_ns();
  if (!force && now - last_progress_ < static_cast<TimeNs>(config_.progress_period_s * 1e9)) return;
  last_progress_ = now;
  const auto s = stats();
  const double wall = ns_to_s(now - progress_start_);
  std::fprintf(stderr,
               "replay: %llu frames, %llu images, %llu scans, data t=%.3f s, %.1f frames/s, ack timeouts %llu, "
               "skipped %llu%s\n",
               static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.images),
               static_cast<unsigned long long>(s.scans), ns_to_s(current_stamp_ - data_start_),
               wall > 0 ? static_cast<double>(s.frames) / wall : 0.0,
               static_cast<unsigned long long>(s.ack_timeouts), static_cast<unsigned long long>(s.frames_skipped),
               paused_ ? " (paused)" : "");
}

Status Replayer::run() {
  auto first = input_->next();
  if (!first) return first.error();
  if (!*first || !std::holds_alternative<dataset::CalibrationEvent>((*first)->event)) {
    return fail(config_.input + ": no calibration at the start of the data (" + input_->description() + ")");
  }
  if (auto s = setup(std::get<dataset::CalibrationEvent>((*first)->event)); !s) return s;
  {
    // The first frame's messages and DDS payloads from pages touched now
    // (common/core/memory.hpp): 2 bytes per pixel of the rig's images.
    std::size_t pixels = 0;
    for (const auto& c : std::get<dataset::CalibrationEvent>((*first)->event).rig.cameras)
      pixels += static_cast<std::size_t>(c.camera.width()) * static_cast<std::size_t>(c.camera.height());
    memory::prefault_heap(2 * pixels);
  }
  if (health_) health_->set_state(msg::SERVICE_OK);
  log().info("replaying {}{}", input_->description(), config_.lockstep ? " in lockstep" : "");
  progress_start_ = last_progress_ = steady_now_ns();

  std::optional<TimeNs> t0;      // first data stamp (window origin)
  TimeNs last_stamp = 0, first_gap = 0;
  TimeNs loop_offset = 0;        // added to every stamp after a loop
  bool have_stamp = false;
  TimeNs frame_stamp = 0;
  std::uint64_t frame = 0;
  bool frame_open = false;       // images of `frame` published, ack not yet awaited
  bool frame_skipped = false;    // live admission: `frame` is not published

  auto close_frame = [&]() {
    if (!frame_open) return;
    frame_open = false;
    if (frame_skipped) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.frames;
    }
    if (health_) health_->add("frames_out");
    if (config_.lockstep) wait_ack(frame, frame_stamp);
    progress(false);
  };

  while (!transport::stop_requested()) {
    while (paused_ && !transport::stop_requested()) std::this_thread::sleep_for(20ms);
    auto n = input_->next();
    if (!n) return n.error();
    std::optional<dataset::PreparedEvent> pe = std::move(*n);
    dataset::Event* e = pe ? &pe->event : nullptr;
    bool at_end = !e;
    if (e && !std::holds_alternative<dataset::CalibrationEvent>(*e)) {
      const TimeNs raw = dataset::event_stamp(*e);
      if (!t0) t0 = raw;
      if (raw < *t0 + s_to_ns(config_.start_s)) continue;
      if (config_.end_s > 0 && raw > *t0 + s_to_ns(config_.end_s)) at_end = true;
    }
    if (at_end) {
      close_frame();
      if (!config_.loop || !t0) break;
      // Again from the start: stamps shifted past the last one, frame_seq goes on.
      if (auto s = input_->rewind(); !s) return s;
      auto cal = input_->next();  // the calibration again
      if (!cal) return cal.error();
      loop_offset += (last_stamp - *t0) + std::max<TimeNs>(first_gap, 1);
      ++stats_.loops;
      log().info("replay: loop {} (stamps shifted by {} ns)", stats_.loops, loop_offset);
      continue;
    }
    if (auto* c = std::get_if<dataset::CalibrationEvent>(&*e)) {  // a new calibration in the data
      close_frame();
      if (auto s = calibration_pub_->publish(msg::to_msg(c->rig, c->rig_name, now_ns())); !s) return s;
      ++stats_.calibrations;
      continue;
    }
    const TimeNs raw = dataset::event_stamp(*e);
    const TimeNs stamp = raw + loop_offset;
    if (!clock_started_ && data_start_ == 0) data_start_ = stamp;
    if (have_stamp && first_gap == 0 && raw > last_stamp) first_gap = raw - last_stamp;
    if (loop_offset == 0) last_stamp = std::max(last_stamp, raw);
    have_stamp = true;
    if (auto* im = std::get_if<dataset::ImageEvent>(&*e)) {
      if (!frame_open || stamp != frame_stamp) {
        close_frame();
        if (stats_.frames > 0 || frame_stamp != 0) ++frame;
        frame_stamp = stamp;
        frame_open = true;
        if (!config_.lockstep && !pace(stamp)) break;
        frame_skipped = !admit_frame(frame);
      }
      current_stamp_ = stamp;
      if (frame_skipped) continue;
      im->stamp_ns = stamp;
      if (auto s = publish_image(*im, pe->prepared, frame); !s) return s;
    } else {
      auto& sc = std::get<dataset::ScanEvent>(*e);
      // In lockstep a scan belongs to the open frame (its stamp is at or after
      // the frame's images and before the next frame's): it must go out before
      // the frame waits for its acknowledgement, or a depth stage would see
      // every frame without the scan that covers it (measured: frame 0 got no
      // depth and every frame waited 100 ms for its scan). Otherwise a scan
      // after the frame's images completes the frame.
      if (!config_.lockstep) close_frame();
      if (!config_.lockstep && !pace(stamp)) break;
      current_stamp_ = stamp;
      sc.stamp_ns = stamp;
      if (auto s = publish_scan(sc, frame); !s) return s;
      progress(false);
    }
  }
  // Reliable readers get everything before we go.
  log().debug("end of data; waiting for reliable readers to acknowledge");
  for (auto& [i, p] : image_pubs_) (void)p->wait_for_acks(5s);
  if (scan_pub_) (void)scan_pub_->wait_for_acks(5s);
  progress(true);
  return {};
}

}  // namespace omnislam::replay
