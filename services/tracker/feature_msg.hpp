// TrackerFrame (fusion/tracking) -> msg::FeatureSet (idl/omnislam/features.idl).
#pragma once

#include <string>

#include "common/msg/messages.hpp"
#include "fusion/tracking/features.hpp"

namespace omnislam::tracker_service {

/// The features of one frame; `trace` is the input image's trace (carried
/// over; the caller adds its stage). Descriptors are sent when known.
msg::FeatureSet to_msg(const tracking::TrackerFrame& frame, const msg::Trace& trace);

/// The answer to a bad image: no features, same trace; the calibrated size.
msg::FeatureSet empty_feature_set(const msg::Trace& trace, int camera_index, int width, int height,
                                  std::uint32_t quota);

/// Stage name in the trace and service name in Health: "tracker<i>".
inline std::string service_name(int camera_index) { return "tracker" + std::to_string(camera_index); }

}  // namespace omnislam::tracker_service
