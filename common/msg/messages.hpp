// The C++ message classes of the DDS contract (generated from idl/ by
// fastddsgen at build time) and their DDS type names.
//
// Include this where messages are built or read. It pulls in only Fast CDR's
// light headers, no DDS middleware.
#pragma once

#include <tuple>

#include "omnislam/msg/common.h"    // generated: idl/omnislam/common.idl
#include "omnislam/msg/features.h"  // generated: idl/omnislam/features.idl
#include "omnislam/msg/health.h"    // generated: idl/omnislam/health.idl
#include "omnislam/msg/replay.h"    // generated: idl/omnislam/replay.idl
#include "omnislam/msg/sensors.h"   // generated: idl/omnislam/sensors.idl
#include "omnislam/msg/state.h"     // generated: idl/omnislam/state.idl

namespace omnislam::msg {

/// DDS type name of a topic type, identical in Fast DDS and Cyclone DDS
/// ("omnislam::msg::Image"): both vendors match topics on it.
template <class T>
struct TypeName;

#define OMNISLAM_TOPIC_TYPE(T) \
  template <>                  \
  struct TypeName<T> {         \
    static constexpr const char* value = "omnislam::msg::" #T; \
  };
OMNISLAM_TOPIC_TYPE(Image)
OMNISLAM_TOPIC_TYPE(RigCalibration)
OMNISLAM_TOPIC_TYPE(PointCloud)
OMNISLAM_TOPIC_TYPE(FeatureSet)
OMNISLAM_TOPIC_TYPE(DepthSet)
OMNISLAM_TOPIC_TYPE(BudgetQuota)
OMNISLAM_TOPIC_TYPE(SelectedFeatures)
OMNISLAM_TOPIC_TYPE(TrackingFeedback)
OMNISLAM_TOPIC_TYPE(RigPose)
OMNISLAM_TOPIC_TYPE(Keyframe)
OMNISLAM_TOPIC_TYPE(MapPoints)
OMNISLAM_TOPIC_TYPE(Health)
OMNISLAM_TOPIC_TYPE(FrameAck)
#undef OMNISLAM_TOPIC_TYPE

template <class T>
inline constexpr const char* type_name_v = TypeName<T>::value;

/// Every type that is published on a topic (used by tests and tools that
/// iterate over the whole contract).
using TopicTypes = std::tuple<Image, RigCalibration, PointCloud, FeatureSet, DepthSet,
                              BudgetQuota, SelectedFeatures, TrackingFeedback, RigPose,
                              Keyframe, MapPoints, Health, FrameAck>;

}  // namespace omnislam::msg
