// Inbox: the messages of every subscription of a service, in arrival order,
// for its one worker thread (the node classes are single-threaded). The DDS
// callbacks only push and never block: when the inbox is full the oldest
// message goes and the push reports it (counted as Health "inbox_dropped").
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "common/transport/health.hpp"
#include "common/transport/typed.hpp"

namespace omnislam::transport {

template <class Event>
class Inbox {
 public:
  explicit Inbox(std::size_t capacity) : capacity_(capacity) {}

  /// False when the oldest message had to be dropped.
  bool push(Event&& e) {
    bool dropped = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (queue_.size() >= capacity_) {
        queue_.pop_front();
        dropped = true;
      }
      queue_.push_back(std::move(e));
    }
    cv_.notify_one();
    return !dropped;
  }
  /// The oldest message, or nullopt when none came within `timeout`.
  std::optional<Event> pop(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, timeout, [this] { return !queue_.empty(); });
    if (queue_.empty()) return std::nullopt;
    Event e = std::move(queue_.front());
    queue_.pop_front();
    return e;
  }

 private:
  const std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Event> queue_;
};

/// A subscriber of T on `topic` (QoS profile `qos`) whose messages go into
/// `inbox`; a drop adds to Health "inbox_dropped". nullptr (reported to
/// Health) when it cannot be created.
template <class T, class Event>
std::unique_ptr<Subscriber<T>> subscribe_into(Participant& p, const std::string& topic, const std::string& qos,
                                              Inbox<Event>& inbox, HealthReporter& health) {
  typename Subscriber<T>::Options o;
  o.on_message = [&inbox, &health](T&& m) {
    if (!inbox.push(Event(std::move(m)))) health.add("inbox_dropped");
  };
  auto s = Subscriber<T>::create(p, topic, qos, std::move(o));
  if (!s) {
    health.report_error(s.error().message);
    return nullptr;
  }
  return std::move(*s);
}

}  // namespace omnislam::transport
