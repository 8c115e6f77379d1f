#include "services/live_bridge/send_queue.hpp"

#include <algorithm>
#include <utility>

namespace omnislam::live {

SendQueue::PerChannel& SendQueue::per_channel(std::uint32_t channel) {
  for (auto& c : channels_)
    if (c.channel == channel) return c;
  channels_.push_back(PerChannel{channel, 0, 0});
  return channels_.back();
}

void SendQueue::forget(const Outgoing& m) {
  bytes_ -= m.size();
  if (m.text) return;
  auto it = std::find_if(channels_.begin(), channels_.end(), [&](const PerChannel& c) { return c.channel == m.channel; });
  it->bytes -= m.size();
  if (--it->count == 0) channels_.erase(it);
}

std::size_t SendQueue::push(Outgoing m) {
  bytes_ += m.size();
  if (!m.text) {
    auto& c = per_channel(m.channel);
    ++c.count;
    c.bytes += m.size();
  }
  queue_.push_back(std::move(m));
  std::size_t dropped = 0;
  while (over_limit() && drop_one()) ++dropped;
  return dropped;
}

bool SendQueue::drop_one() {
  // The channel to thin: most bytes among those with a superseded message, else most bytes.
  const PerChannel* victim = nullptr;
  for (const bool superseded_only : {true, false}) {
    for (const auto& c : channels_)
      if ((!superseded_only || c.count > 1) && (!victim || c.bytes > victim->bytes)) victim = &c;
    if (victim) break;
  }
  // Only control messages, or one binary message alone (bigger than the byte
  // limit, it still goes: alone) are left.
  if (!victim || (channels_.size() == 1 && victim->count == 1)) return false;
  const std::uint32_t channel = victim->channel;
  auto it = std::find_if(queue_.begin(), queue_.end(), [&](const Outgoing& o) { return !o.text && o.channel == channel; });
  forget(*it);
  queue_.erase(it);
  return true;
}

Outgoing SendQueue::pop() {
  Outgoing m = std::move(queue_.front());
  queue_.pop_front();
  forget(m);
  return m;
}

void SendQueue::clear() {
  queue_.clear();
  channels_.clear();
  bytes_ = 0;
}

}  // namespace omnislam::live
