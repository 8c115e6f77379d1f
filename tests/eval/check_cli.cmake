# End-to-end check of omnislam-evaluate (run by CTest as `cmake -P`):
#  1. ape on KITTI 00 ORB-SLAM with SE(3) alignment -> JSON; the figures must
#     be evo's published ones (evo test/data/res_files/orb_ape.zip).
#  2. rpe delta 10 m on the same files -> evo's orb_rpe.zip figures.
#  3. bad input must fail (exit != 0) with a message naming the file.
# Inputs: -DEVALUATE=<tool> -DDATA_DIR_TOOL=<omnislam-test-data-dir> -DWORK=<scratch dir>
# The trajectories are in the test data folder; when it is missing the test
# prints the skip line (CTest: SKIP_REGULAR_EXPRESSION) and stops.
execute_process(COMMAND "${DATA_DIR_TOOL}" RESULT_VARIABLE rc OUTPUT_VARIABLE data_dir
                ERROR_VARIABLE err OUTPUT_STRIP_TRAILING_WHITESPACE)
if(rc EQUAL 3)
  message(STATUS "${data_dir}")
  return()
elseif(NOT rc EQUAL 0)
  message(FATAL_ERROR "${err}")
endif()
set(DATA "${data_dir}/trajectories")
file(MAKE_DIRECTORY "${WORK}")

function(run_tool out_json)
  execute_process(COMMAND "${EVALUATE}" ${ARGN} --json "${out_json}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "omnislam-evaluate ${ARGN} failed (${rc}): ${out}${err}")
  endif()
  message(STATUS "${out}")
endfunction()

# stats.<key> in the JSON, at full precision, must begin with `prefix`
# (CMake has no floating-point compare; a long prefix is as strict).
function(expect_stat json_file key prefix)
  file(READ "${json_file}" text)
  string(JSON value GET "${text}" stats ${key})
  string(FIND "${value}" "${prefix}" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "${json_file}: stats.${key} = ${value}, expected ${prefix}...")
  endif()
endfunction()

function(expect_field json_file expected)
  file(READ "${json_file}" text)
  string(JSON value GET "${text}" ${ARGN})
  if(NOT "${value}" STREQUAL "${expected}")
    message(FATAL_ERROR "${json_file}: ${ARGN} = ${value}, expected ${expected}")
  endif()
endfunction()

# 1. ATE, SE(3)
set(ape "${WORK}/kitti_orb_ape.json")
run_tool("${ape}" ape "${DATA}/KITTI_00_gt.txt" "${DATA}/KITTI_00_ORB.txt" --align se3)
expect_field("${ape}" 4541 association matched)
expect_field("${ape}" OFF association by_time)
expect_field("${ape}" se3 alignment mode)
expect_stat("${ape}" rmse 1.30344971456)
expect_stat("${ape}" mean 1.15699712853)
expect_stat("${ape}" median 1.06562476955)
expect_stat("${ape}" max 3.58794912067)
expect_stat("${ape}" sse 7715.0734402)

# 2. RPE, 10 m, consecutive pairs chosen on the estimate
set(rpe "${WORK}/kitti_orb_rpe.json")
run_tool("${rpe}" rpe "${DATA}/KITTI_00_gt.txt" "${DATA}/KITTI_00_ORB.txt" --delta 10 --delta-unit m)
expect_field("${rpe}" 353 stats count)
expect_stat("${rpe}" rmse 0.22626134329)
expect_stat("${rpe}" max 1.27220907786)

# 3. Bad input: a missing file and a file with a wrong column count.
execute_process(COMMAND "${EVALUATE}" ape "${WORK}/missing.txt" "${DATA}/KITTI_00_ORB.txt"
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "missing.txt: cannot open")
  message(FATAL_ERROR "missing file: exit ${rc}, message '${err}'")
endif()
file(WRITE "${WORK}/bad.tum" "1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n")
execute_process(COMMAND "${EVALUATE}" ape "${WORK}/bad.tum" "${WORK}/bad.tum" --ref-format tum --est-format tum
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(rc EQUAL 0 OR NOT err MATCHES "bad.tum:2: expected 8 numbers")
  message(FATAL_ERROR "bad columns: exit ${rc}, message '${err}'")
endif()
message(STATUS "omnislam-evaluate CLI checks passed")
