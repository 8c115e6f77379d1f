// The Foxglove WebSocket protocol (subprotocol "foxglove.websocket.v1",
// https://github.com/foxglove/ws-protocol docs/spec.md) as plain functions:
// the server's JSON messages (serverInfo, advertise, unadvertise, status),
// the binary Message Data frame, and the parsing of what a client sends
// (subscribe, unsubscribe). No sockets here: ws_server.hpp moves the bytes.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "common/core/result.hpp"

namespace omnislam::live {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

/// Binary opcodes sent by the server (spec "Binary messages").
inline constexpr std::uint8_t kOpMessageData = 0x01;
/// Message Data header: opcode (1) + subscription id (uint32 LE) + log time (uint64 LE, ns).
inline constexpr std::size_t kMessageDataHeaderSize = 1 + 4 + 8;

/// One advertised channel (spec "Advertise").
struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         ///< "cdr" (our IDL topics) or "json" (Foxglove schemas)
  std::string schema_name;      ///< "omnislam::msg::RigPose", "foxglove.PoseInFrame"
  std::string schema;           ///< OMG IDL text or JSON Schema text
  std::string schema_encoding;  ///< "omgidl" or "jsonschema"
};

/// {"op":"serverInfo",...}: no optional capability (no client publishing,
/// parameters, services or time messages).
std::string server_info_json(const std::string& name, const std::string& session_id);
/// {"op":"advertise","channels":[...]}.
std::string advertise_json(std::span<const Channel> channels);
/// {"op":"unadvertise","channelIds":[...]}.
std::string unadvertise_json(std::span<const std::uint32_t> channel_ids);
/// {"op":"status","level":0|1|2,"message":...}; level 0 info, 1 warning, 2 error.
std::string status_json(int level, const std::string& message);

/// The binary Message Data frame: opcode 0x01, subscription id, log time, payload.
std::string message_data_frame(std::uint32_t subscription_id, std::uint64_t log_time_ns,
                               std::string_view payload);
/// Only the 13-byte header of that frame (the payload follows it on the wire).
std::string message_data_header(std::uint32_t subscription_id, std::uint64_t log_time_ns);

struct Subscribe {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;  ///< (subscription id, channel id)
};
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
/// A well-formed message of an op this server does not implement (e.g. "advertise"
/// from a publishing client): answered with a warning status, never a disconnect.
struct UnsupportedOp {
  std::string op;
};
using ClientMessage = std::variant<Subscribe, Unsubscribe, UnsupportedOp>;

/// Parses one text message of a client. Errors name the problem (not JSON,
/// no "op", a subscription without a numeric id/channelId, ...).
Result<ClientMessage> parse_client_message(std::string_view text);

}  // namespace omnislam::live
