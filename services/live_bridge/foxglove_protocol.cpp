#include "services/live_bridge/foxglove_protocol.hpp"

#include <nlohmann/json.hpp>

namespace omnislam::live {

using nlohmann::json;

std::string server_info_json(const std::string& name, const std::string& session_id) {
  return json{{"op", "serverInfo"},
              {"name", name},
              {"capabilities", json::array()},
              {"metadata", json::object()},
              {"sessionId", session_id}}
      .dump();
}

std::string advertise_json(std::span<const Channel> channels) {
  json list = json::array();
  for (const auto& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", std::move(list)}}.dump();
}

std::string unadvertise_json(std::span<const std::uint32_t> channel_ids) {
  return json{{"op", "unadvertise"}, {"channelIds", std::vector<std::uint32_t>(channel_ids.begin(), channel_ids.end())}}
      .dump();
}

std::string status_json(int level, const std::string& message) {
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump();
}

namespace {
template <class T>
void put_le(std::string& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFF));
}
}  // namespace

std::string message_data_header(std::uint32_t subscription_id, std::uint64_t log_time_ns) {
  std::string out;
  out.reserve(kMessageDataHeaderSize);
  out.push_back(static_cast<char>(kOpMessageData));
  put_le(out, subscription_id);
  put_le(out, log_time_ns);
  return out;
}

std::string message_data_frame(std::uint32_t subscription_id, std::uint64_t log_time_ns, std::string_view payload) {
  std::string out = message_data_header(subscription_id, log_time_ns);
  out.append(payload);
  return out;
}

namespace {
Result<std::uint32_t> u32_field(const json& o, const char* key, const std::string& where) {
  const auto it = o.find(key);
  if (it == o.end()) return fail(where + ": missing \"" + key + "\"");
  if (!it->is_number_integer() || it->get<std::int64_t>() < 0 || it->get<std::int64_t>() > 0xFFFFFFFFLL)
    return fail(where + ": \"" + key + "\" must be an integer 0..4294967295, got " + it->dump());
  return static_cast<std::uint32_t>(it->get<std::int64_t>());
}
}  // namespace

Result<ClientMessage> parse_client_message(std::string_view text) {
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return fail("client message is not JSON: '" + std::string(text.substr(0, 80)) + "'");
  if (!j.is_object()) return fail("client message is not a JSON object");
  const auto op_it = j.find("op");
  if (op_it == j.end() || !op_it->is_string()) return fail("client message has no string \"op\"");
  const std::string op = op_it->get<std::string>();
  if (op == "subscribe") {
    const auto s = j.find("subscriptions");
    if (s == j.end() || !s->is_array()) return fail("subscribe: \"subscriptions\" must be an array");
    Subscribe out;
    for (std::size_t i = 0; i < s->size(); ++i) {
      const auto& e = (*s)[i];
      const std::string where = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (!e.is_object()) return fail(where + " is not an object");
      auto id = u32_field(e, "id", where);
      if (!id) return id.error();
      auto ch = u32_field(e, "channelId", where);
      if (!ch) return ch.error();
      out.subscriptions.emplace_back(*id, *ch);
    }
    return ClientMessage{std::move(out)};
  }
  if (op == "unsubscribe") {
    const auto s = j.find("subscriptionIds");
    if (s == j.end() || !s->is_array()) return fail("unsubscribe: \"subscriptionIds\" must be an array");
    Unsubscribe out;
    for (std::size_t i = 0; i < s->size(); ++i) {
      const auto& e = (*s)[i];
      if (!e.is_number_integer() || e.get<std::int64_t>() < 0 || e.get<std::int64_t>() > 0xFFFFFFFFLL)
        return fail("unsubscribe: subscriptionIds[" + std::to_string(i) + "] must be an integer 0..4294967295, got " +
                    e.dump());
      out.subscription_ids.push_back(static_cast<std::uint32_t>(e.get<std::int64_t>()));
    }
    return ClientMessage{std::move(out)};
  }
  return ClientMessage{UnsupportedOp{op}};
}

}  // namespace omnislam::live
