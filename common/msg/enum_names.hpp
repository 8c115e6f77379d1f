// Names of the contract's enums, as the IDL spells them without prefix
// ("OK", "DEGRADED", "NO_RETURN", "METRIC"), for logs, tools and reports.
#pragma once

#include "common/msg/messages.hpp"

namespace omnislam::msg {

inline const char* name(ServiceState s) {
  switch (s) {
    case SERVICE_STARTING: return "STARTING";
    case SERVICE_OK: return "OK";
    case SERVICE_DEGRADED: return "DEGRADED";
    case SERVICE_ERROR: return "ERROR";
    case SERVICE_STOPPING: return "STOPPING";
  }
  return "?";
}

inline const char* name(TrackingState s) {
  switch (s) {
    case TRACKING_INITIALISING: return "INITIALISING";
    case TRACKING_METRIC: return "METRIC";
    case TRACKING_UP_TO_SCALE: return "UP_TO_SCALE";
    case TRACKING_LOST: return "LOST";
    case TRACKING_RELOCALISED: return "RELOCALISED";
    case TRACKING_DEGRADED: return "DEGRADED";
  }
  return "?";
}

inline const char* name(DepthStatus s) {
  switch (s) {
    case DEPTH_OK: return "OK";
    case DEPTH_NO_RETURN: return "NO_RETURN";
    case DEPTH_TOO_SPARSE: return "TOO_SPARSE";
    case DEPTH_POOR_FIT: return "POOR_FIT";
    case DEPTH_GRAZING: return "GRAZING";
    case DEPTH_SPREAD: return "SPREAD";
    case DEPTH_OUT_OF_RANGE: return "OUT_OF_RANGE";
    case DEPTH_STALE_SCAN: return "STALE_SCAN";
    case DEPTH_INVALID_INPUT: return "INVALID_INPUT";
    case DEPTH_OCCLUSION_EDGE: return "OCCLUSION_EDGE";
  }
  return "?";
}

}  // namespace omnislam::msg
