// The transport interface: a DDS participant with raw-CDR writers and readers.
//
// Both backends (Fast DDS through its C++ API, Cyclone DDS through its C API
// with a sertype of our own) move the same CDR bytes, so one family of C++
// message classes (common/msg) serves both; typed.hpp adds the message types.
// No DDS header appears here: services include this, backends hide the vendors.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/transport/config.hpp"
#include "common/transport/qos.hpp"

namespace omnislam::transport {

/// One received sample: CDR bytes (encapsulation header included) + metadata.
struct RawSample {
  std::vector<std::uint8_t> cdr;
  std::int64_t source_timestamp_ns = 0;  ///< writer's clock at write() [ns]
};

class RawWriter {
 public:
  virtual ~RawWriter() = default;
  /// Sends one sample. `cdr` must start with the encapsulation header.
  /// Ownership is taken so that a backend can send without copying.
  virtual Status write(std::vector<std::uint8_t>&& cdr) = 0;
  /// Readers currently matched (discovered, compatible QoS).
  virtual int matched_readers() const = 0;
  /// Blocks until every matched reliable reader acknowledged all samples.
  virtual Status wait_for_acks(std::chrono::milliseconds timeout) = 0;
  const std::string& topic() const { return topic_; }

 protected:
  std::string topic_;
};

/// Called for each received sample, on a middleware thread: keep it short
/// (the typed Subscriber decodes and queues).
using RawCallback = std::function<void(RawSample&&)>;

class RawReader {
 public:
  virtual ~RawReader() = default;
  virtual int matched_writers() const = 0;
  const std::string& topic() const { return topic_; }

 protected:
  std::string topic_;
};

/// A topic seen on the network through discovery (any vendor, any host).
struct DiscoveredTopic {
  std::string topic;
  std::string type_name;
  int writers = 0;  ///< remote writers currently known (other participants)
  int readers = 0;  ///< remote readers currently known
};

class Participant {
 public:
  virtual ~Participant() = default;
  virtual Backend backend() const = 0;
  virtual int domain_id() const = 0;

  /// Creates a writer on `topic` carrying DDS type `type_name`.
  virtual Result<std::unique_ptr<RawWriter>> create_writer(const std::string& topic,
                                                           const std::string& type_name,
                                                           const QosProfile& qos) = 0;
  /// Creates a reader; `on_sample` runs for every sample until the reader is destroyed.
  virtual Result<std::unique_ptr<RawReader>> create_reader(const std::string& topic,
                                                           const std::string& type_name,
                                                           const QosProfile& qos,
                                                           RawCallback on_sample) = 0;

  /// Topics of the other participants in the domain, from discovery so far
  /// (endpoints of this participant are not counted), sorted by name.
  virtual std::vector<DiscoveredTopic> discovered_topics() = 0;

  /// The QoS profiles this participant was configured with.
  const QosLibrary& qos() const { return qos_; }

 protected:
  QosLibrary qos_ = QosLibrary::builtin();
};

/// Creates a participant of the configured backend (the config is validated).
Result<std::unique_ptr<Participant>> create_participant(const TransportConfig& config);

}  // namespace omnislam::transport
