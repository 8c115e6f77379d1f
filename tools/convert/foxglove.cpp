#include "tools/convert/foxglove.hpp"

#include <optional>

#include "common/eval/trajectory_io.hpp"
#include "common/mcap/reader.hpp"
#include "common/msg/cdr.hpp"
#include "common/transport/topic_registry.hpp"
#include "common/transport/topics.hpp"
#include "services/live_bridge/foxglove_convert.hpp"

namespace omnislam::tools {

namespace {

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

/// t - t0 [ns], negative when a message is older than t0 (files are in write order, not always in log-time order).
double since(std::uint64_t t, std::uint64_t t0) { return static_cast<double>(static_cast<std::int64_t>(t - t0)); }

class Output {
 public:
  explicit Output(mcap::Writer& w) : w_(w) {}
  Result<std::uint16_t> copy_channel(const mcap::Reader& r, std::uint16_t in_id) {
    if (auto it = copied_.find(in_id); it != copied_.end()) return it->second;
    const auto& ch = r.channels().at(in_id);
    std::uint16_t schema = 0;
    if (ch.schema_id != 0) {
      if (auto it = schemas_.find(ch.schema_id); it != schemas_.end()) {
        schema = it->second;
      } else if (auto s = r.schemas().find(ch.schema_id); s != r.schemas().end()) {
        auto id = w_.add_schema(s->second.name, s->second.encoding, s->second.data);
        if (!id) return id.error();
        schema = schemas_[ch.schema_id] = *id;
      }
    }
    auto id = w_.add_channel(schema, ch.topic, ch.message_encoding, ch.metadata);
    if (!id) return id.error();
    return copied_[in_id] = *id;
  }
  Status write_live(const live::LiveMessage& m, std::uint64_t log_time, FoxgloveStats& st) {
    auto it = live_.find(m.topic);
    if (it == live_.end()) {
      const char* schema_name = live::live_schema(m.topic);
      if (!schema_name) return fail(m.topic + ": not a converted channel");
      auto schema = live_schemas_.find(schema_name);
      if (schema == live_schemas_.end()) {
        const std::string schema_text = live::json_schema(schema_name);
        auto s = w_.add_schema(schema_name, "jsonschema", bytes(schema_text));
        if (!s) return s.error();
        schema = live_schemas_.emplace(schema_name, *s).first;
      }
      auto c = w_.add_channel(schema->second, m.topic, "json");
      if (!c) return c.error();
      it = live_.emplace(m.topic, std::pair<std::uint16_t, std::uint32_t>{*c, 0}).first;
    }
    ++st.converted[m.topic];
    return w_.write_message(it->second.first, it->second.second++, log_time, log_time, bytes(m.payload));
  }

 private:
  mcap::Writer& w_;
  std::map<std::uint16_t, std::uint16_t> copied_, schemas_;  // input id -> output id
  std::map<std::string, std::uint16_t> live_schemas_;          // schema name -> output id
  std::map<std::string, std::pair<std::uint16_t, std::uint32_t>> live_;  // topic -> (channel, next sequence)
};

}  // namespace

Result<FoxgloveStats> add_foxglove_channels(const std::string& input, mcap::Writer& out, const FoxgloveOptions& o,
                                            const std::function<void(const std::string&)>& on_warning,
                                            const std::function<void(std::uint64_t)>& progress) {
  mcap::ReaderOptions ro;
  ro.on_warning = on_warning;
  auto r = mcap::Reader::open(input, ro);
  if (!r) return r.error();
  Output w(out);
  live::LiveConverter conv(o.live);
  if (!o.ground_truth.empty()) {
    auto t = eval::read_trajectory(o.ground_truth);
    if (!t) return t.error().context("--ground-truth");
    if (t->poses.empty() || !t->has_stamps)
      return fail("--ground-truth: " + o.ground_truth + ": " + (t->poses.empty() ? "no poses" : "no time stamps"));
    conv.set_ground_truth(std::move(*t));
  }
  FoxgloveStats st;
  std::map<std::size_t, std::uint64_t> last_thumbnail;  // camera -> log time
  std::optional<std::uint64_t> last_aggregate;
  std::uint64_t last_log_time = 0;
  auto emit = [&](const std::vector<live::LiveMessage>& ms, std::uint64_t t) -> Status {
    for (const auto& m : ms)
      if (auto s = w.write_live(m, t, st); !s) return s;
    return ok_status();
  };
  while (true) {
    auto next = (*r)->next();
    if (!next) return next.error();
    if (!*next) break;
    const mcap::Message& m = **next;
    auto ch = w.copy_channel(**r, m.channel_id);
    if (!ch) return ch.error();
    if (auto s = out.write_message(*ch, m.sequence, m.log_time, m.publish_time, m.data); !s) return s.error();
    ++st.messages_in;
    if (progress && st.messages_in % 5000 == 0) progress(st.messages_in);
    last_log_time = std::max(last_log_time, m.log_time);

    const auto& channel = (*r)->channels().at(m.channel_id);
    const auto schema = (*r)->schemas().find(channel.schema_id);
    const std::string type = schema == (*r)->schemas().end() ? "" : schema->second.name;
    const std::string where = input + ": " + channel.topic + " message at log time " + std::to_string(m.log_time);
    if (live::converted_topic(channel.topic)) {
      auto conv_out = conv.convert(channel.topic, type, m.data);
      if (!conv_out) {
        ++st.decode_errors;
        if (on_warning) on_warning(where + ": " + conv_out.message());
      } else if (auto s = emit(*conv_out, m.log_time); !s) {
        return s.error();
      }
    } else if (auto cam = live::image_camera(channel.topic); cam && o.thumbnail_hz > 0 && *cam < conv.cameras() &&
                                                        type == msg::type_name_v<msg::Image>) {
      auto last = last_thumbnail.find(*cam);
      if (last == last_thumbnail.end() || since(m.log_time, last->second) >= 1e9 / o.thumbnail_hz) {
        auto im = msg::decode<msg::Image>(m.data, channel.topic);
        auto t = im ? conv.thumbnail(*cam, *im) : Result<live::LiveMessage>(im.error());
        if (!t) {
          ++st.bad_images;
          if (on_warning) on_warning(where + ": " + t.message());
        } else {
          last_thumbnail[*cam] = m.log_time;
          if (auto s = emit({*t}, m.log_time); !s) return s.error();
        }
      }
    }
    if (o.aggregate_hz > 0 &&
        (!last_aggregate || since(m.log_time, *last_aggregate) >= 1e9 / o.aggregate_hz)) {
      auto agg = conv.aggregates();
      if (!agg.empty()) {
        last_aggregate = m.log_time;
        if (auto s = emit(agg, m.log_time); !s) return s.error();
      }
    }
  }
  // The final trajectory and map, whatever the rate.
  if (auto s = emit(conv.aggregates(), last_log_time); !s) return s.error();
  for (const auto& md : (*r)->metadata())
    if (auto s = out.write_metadata(md); !s) return s.error();
  for (const auto& a : (*r)->attachments())
    if (auto s = out.write_attachment(a); !s) return s.error();
  return st;
}

}  // namespace omnislam::tools
