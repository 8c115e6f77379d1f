#include "common/transport/backends.hpp"

namespace omnislam::transport {

Result<std::unique_ptr<Participant>> create_participant(const TransportConfig& config) {
  if (auto s = config.validate(); !s) return s.error();
  QosLibrary qos = QosLibrary::builtin();
  if (!config.qos_profiles_file.empty()) {
    auto lib = QosLibrary::from_yaml_file(config.qos_profiles_file);
    if (!lib) return lib.error();
    qos = std::move(*lib);
  }
  switch (config.backend) {
    case Backend::FastDds:
      return create_fastdds_participant(config, std::move(qos));
    case Backend::Cyclone:
      return create_cyclone_participant(config, std::move(qos));
  }
  return fail("unknown backend");
}

}  // namespace omnislam::transport
