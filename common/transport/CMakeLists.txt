# omnislam::transport — one interface, two DDS backends chosen at run time.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(OpenSSL REQUIRED)  # security.cpp checks the DDS Security files before the vendors do

add_library(omnislam_transport STATIC
  config.cpp
  qos.cpp
  participant.cpp
  health.cpp
  service.cpp
  security.cpp
  fastdds_backend.cpp
  cyclone_backend.cpp)
add_library(omnislam::transport ALIAS omnislam_transport)
target_include_directories(omnislam_transport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_transport
  PUBLIC omnislam::msg omnislam::msg_rig omnislam::core
  PRIVATE fastrtps CycloneDDS::ddsc yaml-cpp OpenSSL::Crypto)
# The default profile (config.hpp: default_profile_file()): what every
# executable reads when given no --config and no OMNISLAM_TRANSPORT_CONFIG.
target_compile_definitions(omnislam_transport PRIVATE
  OMNISLAM_DEFAULT_TRANSPORT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/transport-loopback-fastdds.yaml")
# Cyclone's DDS Security plug-ins (libdds_security_{auth,crypto,ac}.so): Debian
# ships them in libddsc0debian/, outside the loader's path, so the backend
# names them by full path; "" = let Cyclone search its default path.
find_path(OMNISLAM_CYCLONE_SECURITY_LIB_DIR libdds_security_auth.so
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
  NO_DEFAULT_PATH)
if(NOT OMNISLAM_CYCLONE_SECURITY_LIB_DIR)
  set(OMNISLAM_CYCLONE_SECURITY_LIB_DIR "")
endif()
target_compile_definitions(omnislam_transport PRIVATE
  OMNISLAM_CYCLONE_SECURITY_LIB_DIR="${OMNISLAM_CYCLONE_SECURITY_LIB_DIR}")
