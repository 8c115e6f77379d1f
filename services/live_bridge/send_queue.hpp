// One WebSocket client's bounded send queue (ws_server.cpp), apart from the
// sockets so that its drop policy is testable on its own.
//
// Limits: `max_messages` and `max_bytes` queued (the message being written is
// not counted). Text (control) messages are never dropped. When a push goes
// over a limit, messages are dropped one at a time until it fits:
//   1. a message that a newer one of the same channel supersedes, taken
//      from the channel holding the most queued bytes (its oldest);
//   2. when every channel holds only its newest message, the oldest message
//      of the channel holding the most queued bytes.
// So a slow client loses the bulky streams first (images, point clouds) and
// keeps every channel's newest message (the map, the trajectory and the
// statistics, which come rarely), and it loses a pose or a Health message
// only when those are what fills the queue. One binary message is always
// kept: a message bigger than the byte limit still goes, alone.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

namespace omnislam::live {

/// One queued message: the per-client header, then the shared payload.
struct Outgoing {
  bool text = false;
  std::uint32_t channel = 0;  ///< binary messages: the channel id (for the drop policy)
  std::string header;         ///< Message Data header (binary) or the whole text message
  std::shared_ptr<const std::string> payload;
  std::size_t size() const { return header.size() + (payload ? payload->size() : 0); }
};

class SendQueue {
 public:
  SendQueue(std::size_t max_messages, std::size_t max_bytes) : max_messages_(max_messages), max_bytes_(max_bytes) {}

  /// Queues `m`, then drops what the limits require; returns how many were dropped.
  std::size_t push(Outgoing m);
  /// The oldest message; the queue must not be empty.
  Outgoing pop();
  void clear();

  bool empty() const { return queue_.empty(); }
  std::size_t size() const { return queue_.size(); }
  std::size_t bytes() const { return bytes_; }
  const std::deque<Outgoing>& messages() const { return queue_; }

 private:
  struct PerChannel {
    std::uint32_t channel = 0;
    std::size_t count = 0, bytes = 0;
  };
  bool over_limit() const { return queue_.size() > max_messages_ || bytes_ > max_bytes_; }
  PerChannel& per_channel(std::uint32_t channel);
  void forget(const Outgoing& m);
  bool drop_one();

  std::size_t max_messages_, max_bytes_;
  std::deque<Outgoing> queue_;
  std::size_t bytes_ = 0;
  std::vector<PerChannel> channels_;  ///< binary messages queued, per channel (few channels: a flat list)
};

}  // namespace omnislam::live
