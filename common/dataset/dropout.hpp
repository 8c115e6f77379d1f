// Sensor dropouts injected into a dataset as it is read (issue #18, Faults;
// docs/robustness.md "Sensor dropouts"): a DatasetReader that wraps another
// and, inside given time windows, withholds some cameras' images or the
// LiDAR's scans ("silent"), or delivers the images with every pixel zero
// ("black").
//
//   auto spec = dataset::parse_dropout("cameras=1-5,start=10,duration=5,mode=black");
//   auto ds = dataset::with_dropouts(std::move(reader), {*spec});
//
// Spec (one window; `--dropout` of omnislam-inprocess, repeatable):
//   cameras=SET,start=S,duration=D[,mode=silent|black]
//   lidar,start=S,duration=D            (the LiDAR can only be silent)
// SET: a camera index (3), a range (1-5) or indices joined by '+' (0+2+4),
// or "all". start [s] from the first image or scan stamp of the data, duration [s] > 0;
// the window is [start, start + duration). mode defaults to silent.
// Black images keep their size and pixel format (a PNG or JPEG is delivered
// as the raw pixels its decode would give: mono8, rgb8 or mono16, all zero).
// Everything else passes unchanged; rewind() starts the windows afresh.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/core/result.hpp"
#include "common/dataset/dataset.hpp"

namespace omnislam::dataset {

struct DropoutSpec {
  enum class Sensor { cameras, lidar };
  enum class Mode { silent, black };
  Sensor sensor = Sensor::cameras;
  std::vector<int> cameras;  ///< camera indices (sensor == cameras); empty = every camera ("all")
  double start_s = 0;        ///< from the first image/scan stamp [s]
  double duration_s = 0;     ///< > 0 [s]
  Mode mode = Mode::silent;

  bool covers_camera(int index) const;
  /// "cameras=1-5,start=10,duration=5,mode=silent" (normalised; parse_dropout reads it back).
  std::string to_string() const;
};

/// Reads one spec (syntax above); an error names the spec and the bad part.
Result<DropoutSpec> parse_dropout(const std::string& text);
/// Every spec of a repeated --dropout option; the error is the first bad spec's ("dropout '...': ...").
Result<std::vector<DropoutSpec>> parse_dropouts(const std::vector<std::string>& texts);
/// The --dropout option's help text (omnislam-inprocess, omnislam-sensor-replayer).
inline constexpr const char* kDropoutOptionHelp =
    "inject a sensor dropout as the data is read (repeatable): cameras=SET,start=S,duration=D"
    "[,mode=silent|black] (SET: 3, 1-5, 0+2+4 or all) or lidar,start=S,duration=D; S from the first "
    "stamp [s]; silent = not delivered, black = all-zero pixels (docs/robustness.md \"Sensor dropouts\")";

/// Counts of what the wrapper changed (for reports and tests).
struct DropoutCounts {
  std::size_t images_withheld = 0;
  std::size_t images_blacked = 0;
  std::size_t scans_withheld = 0;
};

/// Wraps `inner` (not null) so that the dropouts apply. With no specs the
/// events are unchanged. A spec naming a camera the calibration does not
/// have makes next() fail (naming the spec); a window that starts after the
/// data ended is a warning at the end (`options.on_warning`). `counts`, when
/// given, is updated as events pass (read it once the reader is done).
Result<std::unique_ptr<DatasetReader>> with_dropouts(std::unique_ptr<DatasetReader> inner,
                                                     std::vector<DropoutSpec> specs, DatasetOptions options = {},
                                                     std::shared_ptr<DropoutCounts> counts = nullptr);

}  // namespace omnislam::dataset
