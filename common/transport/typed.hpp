// Typed publishers and subscribers over the raw transport.
//
//   auto pub = Publisher<msg::RigPose>::create(*participant, topics::kRigPose, "state");
//   pub->publish(pose);
//   auto sub = Subscriber<msg::RigPose>::create(*participant, topics::kRigPose, "state");
//   if (auto pose = sub->wait_take(100ms)) ...
//
// A Subscriber decodes on the middleware thread and keeps a bounded queue:
// when the consumer is slower than the data, the oldest sample is dropped and
// counted (newest wins), so no stage ever blocks a faster one. Samples that do
// not decode are counted and the last error is kept (naming the topic and the
// offset); the subscriber goes on with the next sample.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <string>

#include "common/msg/cdr.hpp"
#include "common/msg/messages.hpp"
#include "common/transport/participant.hpp"

namespace omnislam::transport {

namespace detail {
/// Polls `done` every 5 ms until it holds or `timeout` passes.
template <class Pred>
bool wait_until(Pred done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}
}  // namespace detail

template <class T>
class Publisher {
 public:
  static Result<std::unique_ptr<Publisher>> create(Participant& participant,
                                                   const std::string& topic,
                                                   const std::string& qos_profile) {
    auto qos = participant.qos().get(qos_profile);
    if (!qos) return qos.error().context(topic);
    return create(participant, topic, *qos);
  }
  static Result<std::unique_ptr<Publisher>> create(Participant& participant,
                                                   const std::string& topic,
                                                   const QosProfile& qos) {
    auto w = participant.create_writer(topic, msg::type_name_v<T>, qos);
    if (!w) return w.error();
    return std::unique_ptr<Publisher>(new Publisher(std::move(*w)));
  }

  Status publish(const T& message) {
    auto bytes = msg::encode(message);
    if (!bytes) return bytes.error().context(writer_->topic());
    return writer_->write(std::move(*bytes));
  }
  int matched_readers() const { return writer_->matched_readers(); }
  /// Waits until at least `n` readers matched; false on timeout.
  bool wait_for_readers(int n, std::chrono::milliseconds timeout) const {
    return detail::wait_until([&] { return writer_->matched_readers() >= n; }, timeout);
  }
  Status wait_for_acks(std::chrono::milliseconds timeout) { return writer_->wait_for_acks(timeout); }
  RawWriter& raw() { return *writer_; }

 private:
  explicit Publisher(std::unique_ptr<RawWriter> w) : writer_(std::move(w)) {}
  std::unique_ptr<RawWriter> writer_;
};

struct SubscriberCounters {
  std::uint64_t received = 0;       ///< samples that decoded
  std::uint64_t decode_errors = 0;  ///< samples rejected as malformed
  std::uint64_t dropped = 0;        ///< decoded samples dropped because the queue was full
};

template <class T>
class Subscriber {
 public:
  struct Options {
    /// Queue length; when full the oldest sample is dropped (counted).
    std::size_t queue_capacity = 16;
    /// Optional: called on the middleware thread for each decoded sample
    /// instead of queueing it. Keep it short.
    std::function<void(T&&)> on_message;
  };

  static Result<std::unique_ptr<Subscriber>> create(Participant& participant,
                                                    const std::string& topic,
                                                    const std::string& qos_profile,
                                                    Options options = {}) {
    auto qos = participant.qos().get(qos_profile);
    if (!qos) return qos.error().context(topic);
    return create(participant, topic, *qos, std::move(options));
  }
  static Result<std::unique_ptr<Subscriber>> create(Participant& participant,
                                                    const std::string& topic,
                                                    const QosProfile& qos, Options options = {}) {
    auto sub = std::unique_ptr<Subscriber>(new Subscriber(topic, std::move(options)));
    Subscriber* self = sub.get();
    auto r = participant.create_reader(topic, msg::type_name_v<T>, qos,
                                       [self](RawSample&& s) { self->on_raw(std::move(s)); });
    if (!r) return r.error();
    sub->reader_ = std::move(*r);
    return sub;
  }

  ~Subscriber() { reader_.reset(); }  // stop callbacks before members go

  std::optional<T> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    return pop_locked();
  }
  std::optional<T> wait_take(std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, timeout, [this] { return !queue_.empty(); });
    return pop_locked();
  }
  SubscriberCounters counters() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return counters_;
  }
  std::string last_error() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_error_;
  }
  int matched_writers() const { return reader_->matched_writers(); }
  bool wait_for_writers(int n, std::chrono::milliseconds timeout) const {
    return detail::wait_until([&] { return reader_->matched_writers() >= n; }, timeout);
  }
  const std::string& topic() const { return topic_; }

 private:
  Subscriber(std::string topic, Options options)
      : topic_(std::move(topic)), options_(std::move(options)) {}

  void on_raw(RawSample&& s) {
    auto decoded = msg::decode<T>(s.cdr, topic_);
    if (!decoded) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.decode_errors;
      last_error_ = decoded.error().message;
      return;
    }
    if (options_.on_message) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.received;
      }
      options_.on_message(std::move(*decoded));
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++counters_.received;
      if (queue_.size() >= std::max<std::size_t>(1, options_.queue_capacity)) {
        queue_.pop_front();
        ++counters_.dropped;
      }
      queue_.push_back(std::move(*decoded));
    }
    cv_.notify_one();
  }
  std::optional<T> pop_locked() {
    if (queue_.empty()) return std::nullopt;
    T v = std::move(queue_.front());
    queue_.pop_front();
    return v;
  }

  std::string topic_;
  Options options_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<T> queue_;
  SubscriberCounters counters_;
  std::string last_error_;
  std::unique_ptr<RawReader> reader_;
};

}  // namespace omnislam::transport
