# omnislam::transport — one interface, two DDS backends chosen at run time.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CycloneDDS REQUIRED)

add_library(omnislam_transport STATIC
  config.cpp
  qos.cpp
  participant.cpp
  health.cpp
  service.cpp
  fastdds_backend.cpp
  cyclone_backend.cpp)
add_library(omnislam::transport ALIAS omnislam_transport)
target_include_directories(omnislam_transport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_transport
  PUBLIC omnislam::msg omnislam::msg_rig omnislam::core
  PRIVATE fastrtps CycloneDDS::ddsc yaml-cpp)
# The default profile (config.hpp: default_profile_file()): what every
# executable reads when given no --config and no OMNISLAM_TRANSPORT_CONFIG.
target_compile_definitions(omnislam_transport PRIVATE
  OMNISLAM_DEFAULT_TRANSPORT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/transport-loopback-fastdds.yaml")
