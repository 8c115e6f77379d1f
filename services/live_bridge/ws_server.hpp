// The live view's network side: one TCP port serving HTTP (the built-in web
// page, GET only) and WebSocket connections speaking foxglove.websocket.v1
// (foxglove_protocol.hpp), on Boost.Beast with one I/O thread.
//
// publish() never blocks on a client: it hands the payload to every
// subscribed client's bounded send queue and returns. A client slower than
// the data loses queued messages, the bulky streams' superseded ones first
// (send_queue.hpp; counted in Stats::dropped); a stalled client only ever
// holds its own queue. Per client and channel, at
// most `max_rate_hz` messages per second are queued (the rest are counted
// in Stats::throttled). The last message of every channel is kept and sent
// to a new subscriber at once (the calibration, the map and the trajectory
// are published rarely).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "services/live_bridge/foxglove_protocol.hpp"

namespace omnislam::live {

/// A file of the web page, embedded at build time.
struct Page {
  std::string path;          ///< "/" or "/app.js"
  std::string content_type;  ///< "text/html; charset=utf-8"
  std::string body;
};

struct ServerOptions {
  std::string bind_address = "127.0.0.1";  ///< interface address to listen on; 0.0.0.0 = every interface
  std::uint16_t port = 8765;               ///< TCP port; 0 = any free port (see LiveServer::port())
  double max_rate_hz = 0;                  ///< per client and channel; 0 = no limit
  std::size_t queue_messages = 256;        ///< per client: queued messages before one is dropped (send_queue.hpp)
  std::size_t queue_bytes = 32u << 20;     ///< per client: queued bytes before one is dropped
  std::string name = "omnislam-live-bridge";
  Status validate() const;
};

struct ServerStats {
  std::uint64_t clients = 0;         ///< WebSocket clients connected now
  std::uint64_t clients_total = 0;   ///< since start
  std::uint64_t http_requests = 0;
  std::uint64_t sent = 0;            ///< messages written to clients
  std::uint64_t dropped = 0;         ///< messages a client's full queue dropped
  std::uint64_t throttled = 0;       ///< messages not queued because of max_rate_hz
  std::uint64_t bad_requests = 0;    ///< client messages that did not parse or named an unknown channel
};

class LiveServer {
 public:
  /// Binds and starts serving. Errors name the address and why (port in use, bad address).
  static Result<std::unique_ptr<LiveServer>> start(ServerOptions options, std::vector<Page> pages);
  ~LiveServer();

  /// The bound port (the chosen one when options.port was 0).
  std::uint16_t port() const;
  /// Adds a channel (its id is assigned here) and advertises it to connected clients.
  std::uint32_t add_channel(Channel channel);
  /// Does any client subscribe to `channel_id`? (lets the caller skip a costly conversion)
  bool has_subscribers(std::uint32_t channel_id) const;
  /// Sends `payload` to every subscriber of the channel (thread-safe, non-blocking).
  void publish(std::uint32_t channel_id, std::uint64_t log_time_ns, std::string payload);
  ServerStats stats() const;
  /// Stops serving (idempotent; the destructor calls it).
  void stop();

  struct Impl;

 private:
  explicit LiveServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnislam::live
