// A WebSocket client of omnislam-live-bridge that subscribes to every channel
// and then never reads again (tests/live_view, bench/live): written on plain
// sockets so that nothing reads behind the test's back. Its receive buffer is
// 4 KB, so the bridge's writes to it stall almost at once.
//   live::StalledClient c(port);                 // connects, WebSocket handshake
//   c.read_channels_until("omnislam/cam/0/image", 60s);  // reads advertisements
//   c.subscribe_all();                           // and from here on reads nothing
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace omnislam::live {


class StalledClient {
 public:
  explicit StalledClient(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    const int small = 4096;  // a tiny receive window: the bridge's writes stall at once
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      error_ = "connect failed";
      return;
    }
    const std::string req =
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
        "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n";
    send_all(req);
    while (buf_.find("\r\n\r\n") == std::string::npos)
      if (!read_some(std::chrono::seconds(10))) return;
    const auto end = buf_.find("\r\n\r\n") + 4;
    handshake_ = buf_.substr(0, end);
    buf_.erase(0, end);
  }
  ~StalledClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& handshake() const { return handshake_; }
  const std::string& error() const { return error_; }

  /// Reads text frames until an advertise names `topic`; returns every channel id advertised so far.
  std::vector<int> read_channels_until(const std::string& topic, std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    bool seen = false;
    while (!seen && std::chrono::steady_clock::now() < end) {
      std::string text;
      if (!next_frame(text, std::chrono::seconds(10))) break;
      const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
      if (j.is_discarded() || j.value("op", "") != "advertise") continue;
      for (const auto& c : j["channels"]) {
        ids_.push_back(c["id"].get<int>());
        seen = seen || c["topic"] == topic;
      }
    }
    if (!seen) error_ = "no advertise of " + topic;
    return ids_;
  }

  void subscribe_all() {
    nlohmann::json subs = nlohmann::json::array();
    for (int id : ids_) subs.push_back({{"id", id}, {"channelId", id}});
    send_text(nlohmann::json{{"op", "subscribe"}, {"subscriptions", subs}}.dump());
  }

 private:
  void send_all(const std::string& s) {
    std::size_t at = 0;
    while (at < s.size()) {
      const ssize_t n = ::send(fd_, s.data() + at, s.size() - at, MSG_NOSIGNAL);
      if (n <= 0) {
        error_ = "send failed";
        return;
      }
      at += static_cast<std::size_t>(n);
    }
  }
  /// A masked text frame (RFC 6455 5.2: a client masks every frame).
  void send_text(const std::string& payload) {
    std::string f;
    f.push_back(static_cast<char>(0x81));
    const std::size_t n = payload.size();
    if (n < 126) {
      f.push_back(static_cast<char>(0x80 | n));
    } else {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>((n >> 8) & 0xFF));
      f.push_back(static_cast<char>(n & 0xFF));
    }
    const unsigned char mask[4] = {0x12, 0x34, 0x56, 0x78};
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    send_all(f);
  }
  bool read_some(std::chrono::seconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count() * 1000)) <= 0) {
      error_ = "read timed out";
      return false;
    }
    char tmp[65536];
    const ssize_t n = ::recv(fd_, tmp, sizeof tmp, 0);
    if (n <= 0) {
      error_ = "connection closed";
      return false;
    }
    buf_.append(tmp, static_cast<std::size_t>(n));
    return true;
  }
  /// The next complete server message (unmasked frames, fragments joined);
  /// `text` gets text payloads, binary ones give "".
  bool next_frame(std::string& text, std::chrono::seconds timeout) {
    std::string message;
    bool is_text = false;
    while (true) {
      if (buf_.size() >= 2) {
        const auto b0 = static_cast<unsigned char>(buf_[0]), b1 = static_cast<unsigned char>(buf_[1]);
        std::size_t len = b1 & 0x7F, head = 2;
        if (len == 126) {
          head = buf_.size() >= 4 ? 4 : 0;
          if (head) len = (static_cast<std::size_t>(static_cast<unsigned char>(buf_[2])) << 8) |
                          static_cast<unsigned char>(buf_[3]);
        } else if (len == 127) {
          head = buf_.size() >= 10 ? 10 : 0;
          if (head) {
            len = 0;
            for (int i = 0; i < 8; ++i) len = (len << 8) | static_cast<unsigned char>(buf_[2 + i]);
          }
        }
        if (head && buf_.size() >= head + len) {
          const int opcode = b0 & 0x0F;
          if (opcode == 1 || opcode == 2) is_text = opcode == 1;
          message += buf_.substr(head, len);
          buf_.erase(0, head + len);
          if (b0 & 0x80) {  // FIN
            text = is_text ? message : std::string();
            return true;
          }
          continue;
        }
      }
      if (!read_some(timeout)) return false;
    }
  }

  int fd_ = -1;
  std::string buf_, handshake_, error_;
  std::vector<int> ids_;
};

}  // namespace omnislam::live
