// QoS of omnislam/replay/ack (FrameAck): reliable and transient local
// (keep last 64), so an acknowledgement sent before the writer has discovered
// the replayer's reader is still delivered when it does. Readers with the
// registry's "state" profile (volatile) match it too.
#pragma once

#include "common/transport/qos.hpp"

namespace omnislam::transport {

inline QosProfile frame_ack_qos() {
  QosProfile q;
  q.name = "frame_ack";
  q.reliability = Reliability::Reliable;
  q.durability = Durability::TransientLocal;
  q.history = History::KeepLast;
  q.depth = 64;
  return q;
}

}  // namespace omnislam::transport
