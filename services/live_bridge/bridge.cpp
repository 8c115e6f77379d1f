#include "services/live_bridge/bridge.hpp"

#include <algorithm>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "common/core/log.hpp"
#include "common/msg/enum_names.hpp"
#include "common/msg/idl_text.hpp"
#include "common/transport/topic_registry.hpp"
#include "common/transport/topics.hpp"
#include "services/live_bridge/thumbnail.hpp"

namespace omnislam::live {

std::string camera_topic(const std::string& pattern, int i) {
  const auto at = pattern.find("<i>");
  return at == std::string::npos ? pattern : pattern.substr(0, at) + std::to_string(i) + pattern.substr(at + 3);
}

Status Bridge::start() {
  // Converted channels that do not depend on the camera count, and the bridge's own statistics.
  for (const auto& c : fixed_live_channels(converter_.has_ground_truth())) add_json(c);
  ch_stats_ = server_.add_channel({0, "live/stats", "json", kLiveStats, json_schema(kLiveStats), "jsonschema"});
  // Fixed topics: bridged ones, plus the ones the conversions read.
  for (const auto& t : topics::known_topics()) {
    if (t.pattern.find("<i>") != std::string::npos) continue;
    if (auto s = ensure_reader(t.pattern); !s) return s;
  }
  return ok_status();
}

void Bridge::tick() {
  std::optional<msg::RigCalibration> cal;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (new_calibration_) cal = std::move(new_calibration_), new_calibration_.reset();
  }
  if (cal) on_calibration(*cal);
  follow_thumbnail_subscriptions();
  encode_thumbnails();
  const TimeNs now = steady_now_ns();
  if (o_.aggregate_hz > 0 && now - last_aggregate_ns_ >= static_cast<TimeNs>(1e9 / o_.aggregate_hz)) {
    last_aggregate_ns_ = now;
    publish_aggregates();
  }
  if (now - last_stats_ns_ >= 1'000'000'000) {
    publish_stats(now - last_stats_ns_);
    last_stats_ns_ = now;
  }
}

void Bridge::add_json(const LiveChannel& c) {
  const std::uint32_t id = server_.add_channel({0, c.topic, "json", c.schema, json_schema(c.schema), "jsonschema"});
  std::lock_guard<std::mutex> lock(mutex_);
  channels_[c.topic] = id;
}

void Bridge::publish(std::uint64_t log_time, const std::vector<LiveMessage>& messages) {
  for (const auto& m : messages) {
    std::uint32_t channel = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto it = channels_.find(m.topic); it != channels_.end()) channel = it->second;
    }
    if (channel) server_.publish(channel, log_time, m.payload);
  }
}

bool Bridge::wanted_as_cdr(const std::string& topic) const {
  if (o_.topics.empty()) {
    return !topics::topic_matches("omnislam/cam/<i>/image", topic) && topic != topics::kLidarScan;
  }
  for (const auto& p : o_.topics)
    if (topics::topic_matches(p, topic)) return true;
  return false;
}

Status Bridge::ensure_reader(const std::string& topic) {
  if (readers_.count(topic)) return ok_status();
  const bool cdr = wanted_as_cdr(topic);
  if (!cdr && !converted_topic(topic)) return ok_status();
  const auto info = topics::find_topic(topic);
  if (!info) return fail("--topics: '" + topic + "' is not an omnislam topic (docs/topics.md)");
  auto qos = part_.qos().get(info->qos_profile);
  if (!qos) return qos.error().context(topic);
  std::uint32_t channel = 0;
  if (cdr) channel = server_.add_channel({0, topic, "cdr", info->type_name, msg::idl_text(), "omgidl"});
  const std::string type = info->type_name;
  auto reader = part_.create_reader(topic, type, *qos, [this, topic, type, channel](transport::RawSample&& s) {
    on_sample(topic, type, channel, std::move(s));
  });
  if (!reader) return reader.error();
  readers_[topic] = std::move(*reader);
  log().info("bridging {}{}", topic, cdr ? " (cdr)" : " (converted only)");
  return ok_status();
}

void Bridge::on_sample(const std::string& topic, const std::string& type, std::uint32_t channel, transport::RawSample&& s) {
  const auto log_time = static_cast<std::uint64_t>(now_ns());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++counts_[topic];
  }
  // Always handed to the server: it keeps every channel's last message for
  // late subscribers (the calibration is published once).
  if (channel) server_.publish(channel, log_time, std::string(s.cdr.begin(), s.cdr.end()));
  if (type == msg::type_name_v<msg::Image>) {
    on_image(topic, std::move(s));
    return;
  }
  convert(topic, type, s, log_time);
}

void Bridge::convert(const std::string& topic, const std::string& type, const transport::RawSample& s,
                     std::uint64_t log_time) {
  if (type == msg::type_name_v<msg::RigPose>) {
    auto p = msg::decode<msg::RigPose>(s.cdr, topic);
    if (!p) return decode_error(p.message());
    on_pose(*p, log_time);
    return;
  }
  // The camera channels are added on the main loop (on_calibration), before
  // any of their messages can be sent.
  Result<std::vector<LiveMessage>> out = std::vector<LiveMessage>{};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (type == msg::type_name_v<msg::RigCalibration>) {
      auto c = msg::decode<msg::RigCalibration>(s.cdr, topic);
      if (!c) return decode_error(c.message());
      out = converter_.on_calibration(*c);
      new_calibration_ = std::move(*c);
    } else {
      out = converter_.convert(topic, type, s.cdr);
    }
  }
  if (!out) return decode_error(out.message());
  publish(log_time, *out);
}

void Bridge::on_pose(const msg::RigPose& p, std::uint64_t log_time) {
  const TimeNs now = now_ns();
  std::vector<LiveMessage> out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    out = converter_.on_pose(p);
    last_state_ = msg::name(p.state());
    ++poses_;
    const auto& st = p.trace().stages();
    if (!st.empty()) {
      last_latency_ms_ = static_cast<double>(now - st.front().stamp_ns()) / 1e6;
      latency_sum_ms_ += last_latency_ms_;
      ++latency_n_;
      last_stages_.clear();
      for (const auto& stage : st)
        last_stages_.emplace_back(stage.stage().to_string(), static_cast<double>(stage.stamp_ns() - st.front().stamp_ns()) / 1e6);
    }
  }
  publish(log_time, out);
}

void Bridge::on_image(const std::string& topic, transport::RawSample&& s) {
  if (o_.thumbnail_hz <= 0) return;
  const auto cam = image_camera(topic);
  const TimeNs now = steady_now_ns();
  std::lock_guard<std::mutex> lock(mutex_);
  if (!cam || *cam >= cameras_.size()) return;
  auto& c = cameras_[*cam];
  if (!server_.has_subscribers(c.image_channel)) return;
  if (now - c.last_thumbnail_ns < static_cast<TimeNs>(1e9 / o_.thumbnail_hz)) return;
  c.last_thumbnail_ns = now;
  c.pending = std::move(s.cdr);  // newest wins: the main loop encodes it
}

void Bridge::decode_error(const std::string& m) {
  health_.add("decode_errors");
  health_.report_error(m);
}

void Bridge::on_calibration(const msg::RigCalibration& cal) {
  // The converter took the calibration on the DDS thread; here the camera channels and readers.
  const std::size_t n = cal.cameras().size();
  std::size_t have = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    have = cameras_.size();
  }
  for (std::size_t i = have; i < n; ++i) {
    Camera c;
    c.name = cal.cameras()[i].name().to_string();
    for (const auto& ch : camera_live_channels(i)) add_json(ch);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      c.image_channel = channels_.at(camera_live_channels(i)[0].topic);
      cameras_.push_back(std::move(c));
    }
    for (const auto& t : topics::known_topics()) {
      if (t.pattern.find("<i>") == std::string::npos) continue;
      if (auto s = ensure_reader(camera_topic(t.pattern, static_cast<int>(i))); !s) health_.report_error(s.message());
    }
  }
  log().info("calibration '{}': {} cameras", cal.rig_name().to_string(), n);
  health_.set_state(msg::SERVICE_OK);
}

void Bridge::follow_thumbnail_subscriptions() {
  if (o_.thumbnail_hz <= 0) return;
  std::vector<std::uint32_t> channels;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& c : cameras_) channels.push_back(c.image_channel);
  }
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const std::string topic = topics::camera_image(static_cast<int>(i));
    if (readers_.count(topic)) continue;  // bridged as CDR: always read
    const bool want = server_.has_subscribers(channels[i]);
    auto it = thumbnail_readers_.find(topic);
    if (want && it == thumbnail_readers_.end()) {
      auto qos = part_.qos().get("sensor");
      if (!qos) continue;
      auto reader = part_.create_reader(topic, msg::type_name_v<msg::Image>, *qos,
                                        [this, topic](transport::RawSample&& s) { on_sample(topic, msg::type_name_v<msg::Image>, 0, std::move(s)); });
      if (!reader) {
        health_.report_error(reader.message());
        continue;
      }
      thumbnail_readers_[topic] = std::move(*reader);
      log().info("reading {} for thumbnails", topic);
    } else if (!want && it != thumbnail_readers_.end()) {
      thumbnail_readers_.erase(it);  // no lock held: the reader's callbacks end here
      log().info("no thumbnail subscriber: stopped reading {}", topic);
    }
  }
}

void Bridge::encode_thumbnails() {
  std::vector<std::pair<std::size_t, std::vector<std::uint8_t>>> todo;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (std::size_t i = 0; i < cameras_.size(); ++i)
      if (!cameras_[i].pending.empty()) todo.emplace_back(i, std::move(cameras_[i].pending)), cameras_[i].pending.clear();
  }
  for (auto& [i, cdr] : todo) {
    const std::string topic = topics::camera_image(static_cast<int>(i));
    auto im = msg::decode<msg::Image>(cdr, topic);
    if (!im) {
      decode_error(im.message());
      continue;
    }
    std::string frame;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      frame = cameras_[i].name;
    }
    auto t = LiveConverter::thumbnail_of(i, frame, *im, o_.thumbnail_width);  // encoded outside the lock
    if (!t) {
      health_.add("bad_images");
      health_.report_error(topic + ": " + t.message());
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      converter_.set_scale(i, t->scale);
    }
    publish(static_cast<std::uint64_t>(now_ns()), {t->message});
    health_.add("thumbnails");
  }
}

void Bridge::publish_aggregates() {
  std::vector<LiveMessage> out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    out = converter_.aggregates();
  }
  publish(static_cast<std::uint64_t>(now_ns()), out);
}

void Bridge::publish_stats(TimeNs period_ns) {
  nlohmann::json j;
  const auto st = server_.stats();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    nlohmann::json rates = nlohmann::json::object();
    for (const auto& [topic, n] : counts_) {
      const std::uint64_t before = counts_prev_[topic];
      rates[topic] = {{"count", n}, {"hz", static_cast<double>(n - before) * 1e9 / static_cast<double>(period_ns)}};
    }
    counts_prev_ = counts_;
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& [name, ms] : last_stages_) stages.push_back({{"stage", name}, {"ms", ms}});
    j = {{"stamp_ns", now_ns()},
         {"topics", std::move(rates)},
         {"poses", poses_},
         {"tracking_state", last_state_},
         {"latency_ms", {{"last", last_latency_ms_}, {"mean", latency_n_ ? latency_sum_ms_ / latency_n_ : 0.0}}},
         {"last_pose_stages_ms", std::move(stages)},
         {"map_points", converter_.map_points()},
         {"pose_error_m", converter_.pose_error_m() ? nlohmann::json(*converter_.pose_error_m()) : nlohmann::json()},
         {"trajectory_poses", converter_.trajectory_poses()},
         {"clients", st.clients},
         {"sent", st.sent},
         {"dropped", st.dropped},
         {"throttled", st.throttled}};
  }
  server_.publish(ch_stats_, static_cast<std::uint64_t>(now_ns()), j.dump());
  health_.set("clients", st.clients);
  health_.set("clients_total", st.clients_total);
  health_.set("messages_sent", st.sent);
  health_.set("messages_dropped", st.dropped);
  health_.set("messages_throttled", st.throttled);
  health_.set("bad_client_requests", st.bad_requests);
  health_.set("http_requests", st.http_requests);
}

}  // namespace omnislam::live
