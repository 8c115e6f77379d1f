# bench_live_bridge: the lockstep pipeline alone vs the same run with the
# live bridge and a client that never reads (docs/live-view.md "Benchmark").
add_executable(bench_live_bridge bench_live_bridge.cpp)
target_include_directories(bench_live_bridge PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bench_live_bridge PRIVATE
  OMNISLAM_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy"
  OMNISLAM_LAUNCH="$<TARGET_FILE:omnislam-launch>"
  OMNISLAM_SIMULATE="$<TARGET_FILE:omnislam-simulate>"
  OMNISLAM_LIVE_BRIDGE="$<TARGET_FILE:omnislam-live-bridge>")
target_link_libraries(bench_live_bridge PRIVATE omnislam::mcap omnislam::msg nlohmann_json::nlohmann_json)
