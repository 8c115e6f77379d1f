# omnislam-live-bridge: the live view (docs/live-view.md). A Foxglove
# WebSocket server (foxglove.websocket.v1) and a built-in web page on one
# port, fed by the pipeline's topics.
#   omnislam_live      : conversions to Foxglove schemas (LiveConverter: also omnislam-convert --foxglove),
#                        protocol framing, thumbnails, the per-client
#                        send queue and its drop policy (no DDS, no sockets)
#   omnislam_live_server: the HTTP + WebSocket server (Boost.Beast; no DDS)
#   omnislam-live-bridge: bridge.cpp (DDS readers -> server channels) and main.cpp (the service shell)
find_package(Boost 1.74 REQUIRED)
find_package(JPEG REQUIRED)

add_library(omnislam_live STATIC foxglove_protocol.cpp foxglove_convert.cpp thumbnail.cpp live_converter.cpp send_queue.cpp)
add_library(omnislam::live ALIAS omnislam_live)
target_include_directories(omnislam_live PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_live PUBLIC omnislam::msg omnislam::msg_rig omnislam::eval nlohmann_json::nlohmann_json
                      PRIVATE JPEG::JPEG)

set(_web_files index.html app.js)
set(_web_deps "")
foreach(f IN LISTS _web_files)
  list(APPEND _web_deps ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
string(REPLACE ";" "|" _web_names "${_web_files}")
set(_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_pages.cpp)
add_custom_command(
  OUTPUT ${_web_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_web_cpp} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web -DFILES=${_web_names}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${_web_deps} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "embedding the live view's web page"
  VERBATIM)
add_library(omnislam_live_server STATIC ws_server.cpp ${_web_cpp})
add_library(omnislam::live_server ALIAS omnislam_live_server)
target_include_directories(omnislam_live_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(omnislam_live_server PUBLIC omnislam::live omnislam::core Boost::headers Threads::Threads)

add_executable(omnislam-live-bridge main.cpp bridge.cpp)
target_link_libraries(omnislam-live-bridge PRIVATE omnislam::live_server omnislam::transport omnislam::msg_idl
                      CLI11::CLI11 fmt::fmt)
install(TARGETS omnislam-live-bridge RUNTIME DESTINATION bin)
