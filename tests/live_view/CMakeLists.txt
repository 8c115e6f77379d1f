# Live view room (services/live_bridge, docs/live-view.md).
#   test_live_protocol (unit): framing, parsing, conversions, thumbnails; no DDS, no network.
#   test_live_view (multiprocess, DDS domains 220-222): the bridge during a
#   short lockstep replay, read by independent clients: Foxglove's own
#   @foxglove/ws-protocol client (CDR decoded with @foxglove/omgidl-serialization,
#   JSON checked against @foxglove/schemas), a client that never reads, and
#   the built-in page in headless Chromium (playwright-core); and a recording
#   converted by omnislam-convert --foxglove, read with @mcap/core.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
add_executable(test_live_protocol test_live_protocol.cpp)
target_include_directories(test_live_protocol PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_live_protocol PRIVATE omnislam::live ${OpenCV_LIBS} GTest::gtest_main)
gtest_discover_tests(test_live_protocol PROPERTIES LABELS unit)

find_program(NODE_EXECUTABLE NAMES node nodejs)
find_program(NPM_EXECUTABLE npm)
set(LIVE_CLIENT_DIR ${CMAKE_CURRENT_BINARY_DIR}/client)
foreach(f package.json package-lock.json ws_client.js page_check.js schema_check.js mcap_check.js)
  configure_file(client/${f} ${LIVE_CLIENT_DIR}/${f} COPYONLY)
endforeach()
add_test(NAME live_view_npm_ci
  COMMAND ${CMAKE_COMMAND} -DNPM=${NPM_EXECUTABLE} -DDIR=${LIVE_CLIENT_DIR}
          "-DWHAT=the live view tests (tests/live_view/client)"
          -P ${PROJECT_SOURCE_DIR}/tests/support/npm_ci.cmake)
set_tests_properties(live_view_npm_ci PROPERTIES FIXTURES_SETUP live_view_npm LABELS multiprocess TIMEOUT 300)

add_executable(test_live_view test_live_view.cpp)
target_include_directories(test_live_view PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_live_view PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_LAUNCH="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>"
  OMNISLAM_LIVE_BRIDGE="$<TARGET_FILE:omnislam-live-bridge>"
  OMNISLAM_CONVERT="$<TARGET_FILE:omnislam-convert>"
  OMNISLAM_NODE="${NODE_EXECUTABLE}"
  OMNISLAM_LIVE_CLIENT_DIR="${LIVE_CLIENT_DIR}"
  OMNISLAM_LIVE_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(test_live_view PRIVATE omnislam::pipeline omnislam::mcap omnislam::msg nlohmann_json::nlohmann_json
  GTest::gtest_main)
add_dependencies(test_live_view omnislam-live-bridge omnislam-convert omnislam-launch omnislam-simulate omnislam-bin-links
  omnislam-sensor-replayer omnislam-tracker omnislam-depth-registration omnislam-budget-manager
  omnislam-pose-optimiser omnislam-record)
gtest_discover_tests(test_live_view PROPERTIES LABELS multiprocess FIXTURES_REQUIRED live_view_npm RUN_SERIAL TRUE
  TIMEOUT 600)
