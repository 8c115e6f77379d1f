#include "services/live_bridge/ws_server.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "common/core/log.hpp"
#include "services/live_bridge/send_queue.hpp"

namespace omnislam::live {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

Status ServerOptions::validate() const {
  boost::system::error_code ec;
  asio::ip::make_address(bind_address, ec);
  if (ec) return fail("bind address '" + bind_address + "' is not an IPv4/IPv6 address: " + ec.message());
  if (!(max_rate_hz >= 0)) return fail("max rate must be >= 0 Hz (0 = no limit), got " + std::to_string(max_rate_hz));
  if (queue_messages < 1) return fail("client queue must hold at least 1 message");
  if (queue_bytes < 1024) return fail("client queue must hold at least 1024 bytes, got " + std::to_string(queue_bytes));
  return ok_status();
}

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Subscription {
  std::uint32_t id = 0;
  std::int64_t last_sent_ns = 0;
};

}  // namespace

class WsSession;

struct LiveServer::Impl {
  ServerOptions options;
  std::vector<Page> pages;
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::atomic<bool> stopped{false};

  mutable std::mutex mutex;  // channels, last messages, sessions
  std::vector<Channel> channels;
  std::map<std::uint32_t, std::pair<std::uint64_t, std::shared_ptr<const std::string>>> last;  // channel -> (log time, payload)
  std::set<std::shared_ptr<WsSession>> sessions;
  std::map<std::uint32_t, int> subscriber_count;

  std::atomic<std::uint64_t> clients_total{0}, http_requests{0}, sent{0}, dropped{0}, throttled{0}, bad_requests{0};

  void do_accept();
  void on_subscribed(std::uint32_t channel, int delta) {
    std::lock_guard<std::mutex> lock(mutex);
    subscriber_count[channel] += delta;
  }
  bool channel_exists(std::uint32_t id) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& c : channels)
      if (c.id == id) return true;
    return false;
  }
};

// A WebSocket client. Every handler runs on the single I/O thread; the queue
// and subscriptions are also touched by publish() (any thread) under `mutex`.
class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(LiveServer::Impl& server, websocket::stream<beast::tcp_stream> ws)
      : server_(server), ws_(std::move(ws)) {}

  void start(http::request<http::string_body> req) {
    // Pings at half the idle timeout: a client that reads answers them and
    // stays; one that reads nothing for 300 s is disconnected.
    auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.keep_alive_pings = true;
    ws_.set_option(timeouts);
    ws_.auto_fragment(false);  // one frame per message (valid either way; fewer frames)
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
      res.set(http::field::server, "omnislam-live-bridge");
    }));
    ws_.async_accept(req, [self = shared_from_this()](beast::error_code ec) { self->on_accept(ec); });
  }

  /// From publish(): queue (or drop/throttle) one message of a channel.
  void offer(std::uint32_t channel, std::uint64_t log_time_ns, const std::shared_ptr<const std::string>& payload,
             bool ignore_rate = false) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    auto it = subs_by_channel_.find(channel);
    if (it == subs_by_channel_.end()) return;
    const std::int64_t now = steady_ns();
    if (!ignore_rate && server_.options.max_rate_hz > 0 && it->second.last_sent_ns != 0 &&
        static_cast<double>(now - it->second.last_sent_ns) < 1e9 / server_.options.max_rate_hz) {
      ++server_.throttled;
      return;
    }
    it->second.last_sent_ns = now;
    push_locked(Outgoing{false, channel, message_data_header(it->second.id, log_time_ns), payload});
  }

  void send_text(std::string text) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    push_locked(Outgoing{true, 0, std::move(text), nullptr});
  }

  void close() {
    asio::post(ws_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      beast::get_lowest_layer(self->ws_).socket().close(ec);
    });
  }

 private:
  void push_locked(Outgoing m) {
    // Over a limit, the bulky streams' superseded messages go first (send_queue.hpp).
    server_.dropped += queue_.push(std::move(m));
    if (!writing_ && accepted_) {
      writing_ = true;
      asio::post(ws_.get_executor(), [self = shared_from_this()] { self->write_next(); });
    }
  }

  void on_accept(beast::error_code ec) {
    if (ec) {
      log().info("WebSocket handshake failed: {}", ec.message());
      finish();
      return;
    }
    ++server_.clients_total;
    std::vector<Channel> channels;
    {
      std::lock_guard<std::mutex> lock(server_.mutex);
      channels = server_.channels;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      accepted_ = true;
    }
    send_text(server_info_json(server_.options.name, std::to_string(session_stamp_)));
    send_text(advertise_json(channels));
    read_next();
  }

  void read_next() {
    ws_.async_read(buffer_, [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (ec) {
      finish();
      return;
    }
    const bool text = ws_.got_text();
    std::string data = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    if (!text) {
      ++server_.bad_requests;
      send_text(status_json(1, "binary client messages (client publishing, service calls) are not supported"));
    } else {
      handle_text(data);
    }
    read_next();
  }

  void handle_text(const std::string& data) {
    auto m = parse_client_message(data);
    if (!m) {
      ++server_.bad_requests;
      send_text(status_json(2, m.error().message));
      return;
    }
    if (auto* s = std::get_if<Subscribe>(&*m)) {
      for (const auto& [sub_id, channel] : s->subscriptions) {
        std::string problem;
        if (!server_.channel_exists(channel)) problem = "subscribe: unknown channel " + std::to_string(channel);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (problem.empty() && sub_ids_.count(sub_id))
            problem = "subscribe: subscription id " + std::to_string(sub_id) + " is already in use";
          if (problem.empty() && subs_by_channel_.count(channel))
            problem = "subscribe: channel " + std::to_string(channel) + " is already subscribed";
          if (problem.empty()) {
            sub_ids_[sub_id] = channel;
            subs_by_channel_[channel] = Subscription{sub_id, 0};
          }
        }
        if (!problem.empty()) {
          ++server_.bad_requests;
          send_text(status_json(1, problem));
          continue;
        }
        server_.on_subscribed(channel, +1);
        std::pair<std::uint64_t, std::shared_ptr<const std::string>> latest;
        {
          std::lock_guard<std::mutex> lock(server_.mutex);
          if (auto it = server_.last.find(channel); it != server_.last.end()) latest = it->second;
        }
        if (latest.second) offer(channel, latest.first, latest.second, /*ignore_rate=*/true);
      }
    } else if (auto* u = std::get_if<Unsubscribe>(&*m)) {
      for (auto sub_id : u->subscription_ids) {
        std::uint32_t channel = 0;
        bool found = false;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          if (auto it = sub_ids_.find(sub_id); it != sub_ids_.end()) {
            channel = it->second;
            found = true;
            sub_ids_.erase(it);
            subs_by_channel_.erase(channel);
          }
        }
        if (found) server_.on_subscribed(channel, -1);
        else {
          ++server_.bad_requests;
          send_text(status_json(1, "unsubscribe: no subscription " + std::to_string(sub_id)));
        }
      }
    } else if (auto* o = std::get_if<UnsupportedOp>(&*m)) {
      ++server_.bad_requests;
      send_text(status_json(1, "op '" + o->op + "' is not supported by this server (subscribe, unsubscribe only)"));
    }
  }

  void write_next() {
    Outgoing* m = nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_ || queue_.empty()) {
        writing_ = false;
        return;
      }
      in_flight_ = queue_.pop();
      m = &in_flight_;
    }
    ws_.text(m->text);
    std::array<asio::const_buffer, 2> buffers{asio::buffer(m->header),
                                              m->payload ? asio::buffer(*m->payload) : asio::const_buffer()};
    ws_.async_write(buffers, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) {
        self->finish();
        return;
      }
      if (!self->in_flight_.text) ++self->server_.sent;
      self->write_next();
    });
  }

  void finish() {
    std::map<std::uint32_t, Subscription> subs;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (closed_) return;
      closed_ = true;
      subs.swap(subs_by_channel_);
      queue_.clear();
    }
    for (const auto& [channel, s] : subs) server_.on_subscribed(channel, -1);
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
    std::lock_guard<std::mutex> lock(server_.mutex);
    server_.sessions.erase(shared_from_this());
  }

  LiveServer::Impl& server_;
  websocket::stream<beast::tcp_stream> ws_;
  beast::flat_buffer buffer_;
  std::int64_t session_stamp_ = steady_ns();

  std::mutex mutex_;
  bool accepted_ = false, writing_ = false, closed_ = false;
  SendQueue queue_{server_.options.queue_messages, server_.options.queue_bytes};
  Outgoing in_flight_;
  std::map<std::uint32_t, std::uint32_t> sub_ids_;           // subscription id -> channel
  std::map<std::uint32_t, Subscription> subs_by_channel_;    // channel -> subscription
};

// One TCP connection until it upgrades to WebSocket (or closes): GET of the page files.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(LiveServer::Impl& server, tcp::socket socket) : server_(server), stream_(std::move(socket)) {}
  void start() { read(); }

 private:
  void read() {
    req_ = {};
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, req_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      self->on_read(ec);
    });
  }

  void on_read(beast::error_code ec) {
    if (ec) return;  // closed, timed out or garbage: nothing to answer
    ++server_.http_requests;
    if (websocket::is_upgrade(req_)) {
      const std::string offered(req_[http::field::sec_websocket_protocol]);
      if (offered.find(kSubprotocol) == std::string::npos) {
        respond(http::status::bad_request, "text/plain",
                std::string("this server speaks only the WebSocket subprotocol ") + kSubprotocol +
                    "; the request offered '" + offered + "'\n");
        return;
      }
      stream_.expires_never();
      auto session = std::make_shared<WsSession>(server_, websocket::stream<beast::tcp_stream>(std::move(stream_)));
      {
        std::lock_guard<std::mutex> lock(server_.mutex);
        server_.sessions.insert(session);
      }
      session->start(std::move(req_));
      return;
    }
    if (req_.method() != http::verb::get && req_.method() != http::verb::head) {
      respond(http::status::method_not_allowed, "text/plain", "only GET and HEAD\n");
      return;
    }
    std::string target(req_.target());
    if (auto q = target.find('?'); q != std::string::npos) target.resize(q);
    for (const auto& p : server_.pages) {
      if (p.path == target || (target == "/index.html" && p.path == "/")) {
        respond(http::status::ok, p.content_type, p.body);
        return;
      }
    }
    respond(http::status::not_found, "text/plain", "no such page: " + target + "\n");
  }

  void respond(http::status status, const std::string& type, const std::string& body) {
    auto res = std::make_shared<http::response<http::string_body>>(status, req_.version());
    res->set(http::field::server, "omnislam-live-bridge");
    res->set(http::field::content_type, type);
    res->set(http::field::cache_control, "no-store");
    res->keep_alive(req_.keep_alive() && status == http::status::ok);
    if (req_.method() != http::verb::head) res->body() = body;
    res->prepare_payload();
    http::async_write(stream_, *res, [self = shared_from_this(), res](beast::error_code ec, std::size_t) {
      if (ec || !res->keep_alive()) {
        beast::error_code ignored;
        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
        return;
      }
      self->read();
    });
  }

  LiveServer::Impl& server_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  http::request<http::string_body> req_;
};

void LiveServer::Impl::do_accept() {
  acceptor.async_accept(asio::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    if (stopped) return;
    if (!ec) std::make_shared<HttpSession>(*this, std::move(socket))->start();
    do_accept();
  });
}

Result<std::unique_ptr<LiveServer>> LiveServer::start(ServerOptions options, std::vector<Page> pages) {
  if (auto s = options.validate(); !s) return s.error();
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  impl->pages = std::move(pages);
  const std::string where = impl->options.bind_address + ":" + std::to_string(impl->options.port);
  boost::system::error_code ec;
  const tcp::endpoint endpoint(asio::ip::make_address(impl->options.bind_address), impl->options.port);
  impl->acceptor.open(endpoint.protocol(), ec);
  if (!ec) impl->acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) impl->acceptor.bind(endpoint, ec);
  if (!ec) impl->acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return fail("cannot listen on " + where + ": " + ec.message());
  impl->do_accept();
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->ioc.run(); });
  return std::unique_ptr<LiveServer>(new LiveServer(std::move(impl)));
}

LiveServer::LiveServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LiveServer::~LiveServer() { stop(); }

void LiveServer::stop() {
  if (!impl_ || impl_->stopped.exchange(true)) return;
  asio::post(impl_->ioc, [this] {
    beast::error_code ec;
    impl_->acceptor.close(ec);
  });
  std::set<std::shared_ptr<WsSession>> sessions;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    sessions = impl_->sessions;
  }
  for (auto& s : sessions) s->close();
  // Give the closes a moment, then stop the loop whatever is pending.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  impl_->ioc.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->sessions.clear();
}

std::uint16_t LiveServer::port() const {
  boost::system::error_code ec;
  const auto ep = impl_->acceptor.local_endpoint(ec);
  return ec ? 0 : ep.port();
}

std::uint32_t LiveServer::add_channel(Channel channel) {
  std::set<std::shared_ptr<WsSession>> sessions;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    channel.id = static_cast<std::uint32_t>(impl_->channels.size() + 1);
    impl_->channels.push_back(channel);
    sessions = impl_->sessions;
  }
  const std::string text = advertise_json(std::span<const Channel>(&channel, 1));
  for (auto& s : sessions) s->send_text(text);
  return channel.id;
}

bool LiveServer::has_subscribers(std::uint32_t channel_id) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto it = impl_->subscriber_count.find(channel_id);
  return it != impl_->subscriber_count.end() && it->second > 0;
}

void LiveServer::publish(std::uint32_t channel_id, std::uint64_t log_time_ns, std::string payload) {
  auto shared = std::make_shared<const std::string>(std::move(payload));
  std::set<std::shared_ptr<WsSession>> sessions;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->last[channel_id] = {log_time_ns, shared};
    sessions = impl_->sessions;
  }
  for (auto& s : sessions) s->offer(channel_id, log_time_ns, shared);
}

ServerStats LiveServer::stats() const {
  ServerStats s;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    s.clients = impl_->sessions.size();
  }
  s.clients_total = impl_->clients_total;
  s.http_requests = impl_->http_requests;
  s.sent = impl_->sent;
  s.dropped = impl_->dropped;
  s.throttled = impl_->throttled;
  s.bad_requests = impl_->bad_requests;
  return s;
}

}  // namespace omnislam::live
