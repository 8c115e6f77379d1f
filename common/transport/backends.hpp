// Internal: the backend constructors (used by create_participant only).
#pragma once

#include <memory>

#include "common/transport/participant.hpp"

namespace omnislam::transport {

Result<std::unique_ptr<Participant>> create_fastdds_participant(const TransportConfig& config,
                                                                QosLibrary qos);
Result<std::unique_ptr<Participant>> create_cyclone_participant(const TransportConfig& config,
                                                                QosLibrary qos);

}  // namespace omnislam::transport
