# MCAP room: our writer/reader (unit), and the independent npm validator.
add_executable(test_mcap test_mcap_format.cpp)
target_include_directories(test_mcap PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(test_mcap PRIVATE omnislam::mcap GTest::gtest_main)
gtest_discover_tests(test_mcap PROPERTIES LABELS unit)

# Independent validation: Foxglove's @mcap/core + omgidl decoders (Node.js)
# read the files our C++ writes. `npm ci` is a CTest fixture into the build tree.
# Neither is `unit`: the fixture fetches from the npm registry (network) and
# test_mcap_npm spawns node; both are `multiprocess`, like live_view_npm_ci.
# So tools/run-tests' first stage (-L unit) needs no network and its second
# (-LE 'long|unit') runs mcap_npm_ci once, before test_mcap_npm and
# test_replay_record (FIXTURES_REQUIRED mcap_npm). Before, test_mcap_npm was
# `unit` and the fixture ran in both stages.
if(OMNISLAM_WITH_DDS)
  find_program(NODE_EXECUTABLE NAMES node nodejs)
  find_program(NPM_EXECUTABLE npm)
  set(VALIDATOR_DIR ${CMAKE_CURRENT_BINARY_DIR}/validator)
  foreach(f package.json package-lock.json validate.js)
    configure_file(validator/${f} ${VALIDATOR_DIR}/${f} COPYONLY)
  endforeach()
  add_test(NAME mcap_npm_ci
    COMMAND ${CMAKE_COMMAND} -DNPM=${NPM_EXECUTABLE} -DDIR=${VALIDATOR_DIR}
            "-DWHAT=the MCAP validator (tests/mcap/validator)"
            -P ${PROJECT_SOURCE_DIR}/tests/support/npm_ci.cmake)
  set_tests_properties(mcap_npm_ci PROPERTIES FIXTURES_SETUP mcap_npm LABELS multiprocess TIMEOUT 300)

  add_executable(test_mcap_npm test_mcap_npm.cpp)
  target_include_directories(test_mcap_npm PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(test_mcap_npm PRIVATE
    OMNISLAM_NODE="${NODE_EXECUTABLE}" OMNISLAM_MCAP_VALIDATOR="${VALIDATOR_DIR}/validate.js")
  target_link_libraries(test_mcap_npm PRIVATE omnislam::dataset nlohmann_json::nlohmann_json
                        GTest::gtest_main)
  gtest_discover_tests(test_mcap_npm PROPERTIES LABELS multiprocess FIXTURES_REQUIRED mcap_npm TIMEOUT 180)
endif()
