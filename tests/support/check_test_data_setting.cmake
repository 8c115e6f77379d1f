# The test data setting (tests/support/test_data.hpp), run by CTest as `cmake -P`:
#  1. OMNISLAM_TEST_DATA=<missing folder>: a real-data test is reported skipped,
#     exit 0, with one line naming the folder; omnislam-test-data-dir exits 3.
#  2. ... and OMNISLAM_REQUIRE_TEST_DATA=1: the same test fails, naming the
#     folder and the switch; omnislam-test-data-dir exits 2.
#  3. OMNISLAM_TEST_DATA=<an existing folder>: the tool prints that folder.
# Inputs: -DTEST_BIN=<gtest binary> -DFILTER=<one real-data test> -DTOOL=<omnislam-test-data-dir>
#         -DWORK=<scratch dir>
set(missing "${WORK}/no-such-data-folder")
file(REMOVE_RECURSE "${missing}")
set(marker "real-data test not run: no test data folder ${missing}")

execute_process(COMMAND ${CMAKE_COMMAND} -E env OMNISLAM_TEST_DATA=${missing} --unset=OMNISLAM_REQUIRE_TEST_DATA
                        "${TEST_BIN}" --gtest_filter=${FILTER}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(FIND "${out}" "${marker}" at_marker)
string(FIND "${out}" "[  SKIPPED ] 1 test" at_skipped)
if(NOT rc EQUAL 0 OR at_marker EQUAL -1 OR at_skipped EQUAL -1)
  message(FATAL_ERROR "missing folder: expected a skip naming ${missing}; exit ${rc}:\n${out}${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env OMNISLAM_TEST_DATA=${missing} --unset=OMNISLAM_REQUIRE_TEST_DATA
                        "${TOOL}" RESULT_VARIABLE rc OUTPUT_VARIABLE out)
if(NOT rc EQUAL 3 OR NOT out MATCHES "no test data folder")
  message(FATAL_ERROR "omnislam-test-data-dir, missing folder: exit ${rc} (expected 3): ${out}")
endif()

execute_process(COMMAND ${CMAKE_COMMAND} -E env OMNISLAM_TEST_DATA=${missing} OMNISLAM_REQUIRE_TEST_DATA=1
                        "${TEST_BIN}" --gtest_filter=${FILTER}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
# The failure must not carry the skip line (CTest would report it skipped).
string(FIND "${out}" "required test data missing: no test data folder ${missing}" at_required)
string(FIND "${out}" "real-data test not run" at_marker)
string(FIND "${out}" "[  FAILED  ] 1 test" at_failed)
if(rc EQUAL 0 OR at_required EQUAL -1 OR NOT at_marker EQUAL -1 OR at_failed EQUAL -1
   OR NOT out MATCHES "OMNISLAM_REQUIRE_TEST_DATA is set")
  message(FATAL_ERROR "missing folder, required: expected a failure naming ${missing}; exit ${rc}:\n${out}${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env OMNISLAM_TEST_DATA=${missing} OMNISLAM_REQUIRE_TEST_DATA=1
                        "${TOOL}" RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "OMNISLAM_REQUIRE_TEST_DATA is set" OR err MATCHES "not run")
  message(FATAL_ERROR "omnislam-test-data-dir, required: exit ${rc} (expected 2): ${err}")
endif()

file(MAKE_DIRECTORY "${WORK}/some-data")
execute_process(COMMAND ${CMAKE_COMMAND} -E env OMNISLAM_TEST_DATA=${WORK}/some-data OMNISLAM_REQUIRE_TEST_DATA=1
                        "${TOOL}" RESULT_VARIABLE rc OUTPUT_VARIABLE out OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0 OR NOT out STREQUAL "${WORK}/some-data")
  message(FATAL_ERROR "omnislam-test-data-dir, present folder: exit ${rc}, printed '${out}'")
endif()
message(STATUS "test data setting checks passed")
