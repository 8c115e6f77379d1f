# Sensor dropouts (issue #18, Faults; docs/robustness.md "Sensor dropouts"):
# the dropout reader and the in-process pipeline with cameras / the LiDAR
# withheld or blacked out. In-process, no network: label unit. The two
# simulated sequences are made once by the fixture tests dropout.simulate_seed<N>.
add_executable(test_dropout test_dropout.cpp test_dropout_pipeline.cpp)
target_include_directories(test_dropout PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(test_dropout PRIVATE OMNISLAM_DROPOUT_WORK="${CMAKE_CURRENT_BINARY_DIR}/work")
target_link_libraries(test_dropout PRIVATE omnislam::pipeline omnislam::dataset omnislam::eval omnislam::image_wire omnislam::tracker_shell GTest::gtest_main)
foreach(seed 1 2)
  add_test(NAME dropout.simulate_seed${seed}
    COMMAND omnislam-simulate --preset ladybug5 --scale 0.25 --duration 16 --trajectory loop --seed ${seed}
            --lidar-beams 32 --force --out ${CMAKE_CURRENT_BINARY_DIR}/work/seed${seed})
  set_tests_properties(dropout.simulate_seed${seed} PROPERTIES LABELS unit FIXTURES_SETUP dropout_sequences TIMEOUT 300)
endforeach()
# One fixture name for both sequences: a list ("a;b") given to gtest_discover_tests'
# PROPERTIES reaches the tests as its first element only (the seed-2 cases then
# ran before their sequence existed).
gtest_discover_tests(test_dropout TEST_PREFIX "dropout." PROPERTIES LABELS unit TIMEOUT 300
  FIXTURES_REQUIRED dropout_sequences)
