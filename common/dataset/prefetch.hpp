// Read-ahead over a DatasetReader: a reader thread pulls events ahead of the
// consumer and a few worker threads run a `prepare` step on them (e.g. the
// replayer's PNG decode), so that the consumer gets each event ready when it
// needs it. Events come out in exactly the order the reader gives them, with
// the same bytes as reading and preparing them in the caller's thread: only
// where the work runs changes.
//
//   dataset::PrefetchOptions o;
//   o.prepare = [](dataset::Event& e) { return decode_images(e); };
//   auto pf = dataset::PrefetchReader::create(std::move(reader), o);
//   while (auto e = (*pf)->next()) {          // Result<optional<PreparedEvent>>
//     if (!*e) break;                         // end of the data
//     if (!(*e)->prepared) warn((*e)->prepared.message());  // that event's prepare failed
//   }
//
// Why: the sensor replayer decoded 6 x 1616x1232 PNGs per frame on its own
// thread before publishing, on the critical path of every frame (lockstep) and
// of the latency from capture to pose (live). A real camera hands over pixels
// at its exposure time; read-ahead gives replay the same property.
//
// Bounded: at most max_events events are read ahead (the memory is about
// max_events x the largest event). The reader's own warnings still go to its
// DatasetOptions::on_warning, now from the reader thread.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "common/dataset/dataset.hpp"

namespace omnislam::dataset {

struct PrefetchOptions {
  /// Events read ahead of the consumer (>= 1). 16 = two frames of a 6-camera
  /// rig with its scans, plus slack.
  int max_events = 16;
  /// Threads that run `prepare` (>= 1); image events are prepared in parallel.
  int workers = 2;
  /// Run on every image and scan event (not on calibrations) in a worker
  /// thread. A failure is delivered with that event (PreparedEvent::prepared);
  /// the stream goes on. Empty: no preparation (read-ahead only).
  std::function<Status(Event&)> prepare;

  Status validate() const;  ///< names the bad key ("prefetch.max_events: ...")
};

struct PreparedEvent {
  Event event;
  Status prepared;  ///< the result of PrefetchOptions::prepare for this event (ok when none)
};

class PrefetchReader {
 public:
  /// Starts reading ahead at once. Errors: invalid options, a null reader.
  static Result<std::unique_ptr<PrefetchReader>> create(std::unique_ptr<DatasetReader> reader,
                                                        PrefetchOptions options = {});
  ~PrefetchReader();  ///< stops and joins every thread
  PrefetchReader(const PrefetchReader&) = delete;
  PrefetchReader& operator=(const PrefetchReader&) = delete;

  /// The next event in reader order, prepared; nullopt at the end; an error
  /// when the reader failed (as DatasetReader::next: nothing more can be read).
  Result<std::optional<PreparedEvent>> next();
  /// Back to the start (drops what was read ahead, rewinds the reader).
  Status rewind();
  std::string description() const;

 private:
  struct State;
  explicit PrefetchReader(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace omnislam::dataset
