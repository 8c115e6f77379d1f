// QoS profiles by name, applied identically to both DDS backends.
//
// Vendor defaults differ (history depth, reliability of readers, blocking
// time), so every reader and writer is created from one of these explicit
// profiles. The built-in set matches deploy/qos_profiles.yaml; a deployment
// can override or add profiles with that file.
#pragma once

#include <map>
#include <string>

#include "common/core/result.hpp"

namespace omnislam::transport {

enum class Reliability { BestEffort, Reliable };
enum class Durability { Volatile, TransientLocal };
enum class History { KeepLast, KeepAll };

struct QosProfile {
  std::string name;
  Reliability reliability = Reliability::Reliable;
  Durability durability = Durability::Volatile;
  History history = History::KeepLast;
  /// Samples kept per writer/reader with KeepLast (>= 1).
  int depth = 10;
  /// With KeepAll: most samples a reader or writer holds (>= 1); a reliable
  /// writer blocks (up to max_blocking_time_s) when a reader is this far behind.
  int max_samples = 100000;
  /// Longest a reliable write may block on a full history [s] (> 0).
  double max_blocking_time_s = 1.0;

  /// Rejects impossible settings, naming the profile and field.
  Status validate() const;
};

/// Built-in profiles:
/// - "sensor":      best effort, volatile, keep last 2 (images, scans: newest wins)
/// - "state":       reliable, transient local, keep last 10 (features, depth, poses, quotas; a late-matched reader still gets them)
/// - "calibration": reliable, transient local, keep last 1 (late joiners get it)
/// - "stream":      reliable, volatile, keep all (lossless: lockstep replay, recording)
/// - "health":      reliable, transient local, keep last 1 (last state of each service)
class QosLibrary {
 public:
  static QosLibrary builtin();
  /// Reads profiles from YAML (see deploy/qos_profiles.yaml), on top of the
  /// built-in ones. Errors name the file, the profile and the key.
  static Result<QosLibrary> from_yaml_file(const std::string& path);

  Result<QosProfile> get(const std::string& name) const;
  const std::map<std::string, QosProfile>& profiles() const { return profiles_; }
  void set(const QosProfile& profile) { profiles_[profile.name] = profile; }

 private:
  std::map<std::string, QosProfile> profiles_;
};

}  // namespace omnislam::transport
