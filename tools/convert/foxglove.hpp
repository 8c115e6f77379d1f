// omnislam-convert --foxglove: a recording (omnislam-record's MCAP) -> the
// same recording plus the live view's converted channels (live/pose,
// live/tf, live/tf/cameras, live/trajectory, live/map, live/health,
// live/cam/<i>/features and, from recorded images, live/cam/<i>/image), so
// that Foxglove's 3D and image panels draw it as they draw the live bridge
// (docs/live-view.md). Conversions by services/live_bridge/live_converter.hpp,
// the bridge's own; times are the recording's log times.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "common/core/result.hpp"
#include "common/mcap/writer.hpp"
#include "services/live_bridge/live_converter.hpp"

namespace omnislam::tools {

struct FoxgloveOptions {
  live::LiveConverterOptions live;
  double thumbnail_hz = 5;  ///< per camera, in log time; 0 = no thumbnails
  double aggregate_hz = 2;  ///< live/trajectory and live/map, in log time (and once at the end)
  std::string ground_truth;  ///< reference trajectory for live/ground_truth ("" = none; LiveConverter::set_ground_truth)
};

struct FoxgloveStats {
  std::uint64_t messages_in = 0;                      ///< copied as they are
  std::map<std::string, std::uint64_t> converted;     ///< per live/* topic
  std::uint64_t decode_errors = 0, bad_images = 0;    ///< messages that converted to nothing (warned)
};

/// Reads `input` (an MCAP file) and o.ground_truth (if any), writes every schema, channel, message,
/// metadata record and attachment into `out` unchanged, and the converted
/// channels beside them. Errors: the input or the ground truth does not
/// open or read, or a write fails;
/// a message that does not decode is a warning (on_warning) and counted.
/// `progress` is called now and then with the messages read so far.
Result<FoxgloveStats> add_foxglove_channels(const std::string& input, mcap::Writer& out, const FoxgloveOptions& o,
                                            const std::function<void(const std::string&)>& on_warning,
                                            const std::function<void(std::uint64_t)>& progress = {});

}  // namespace omnislam::tools
