# End-to-end check of omnislam-simulate (run by CTest as `cmake -P`):
#  1. a tiny run writes the folder (data.csv rows, PNGs, LiDAR, GT, YAMLs);
#  2. bad options fail (exit != 0) with a message naming the option.
# Inputs: -DSIMULATE=<tool> -DWORK=<scratch dir>
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

execute_process(COMMAND "${SIMULATE}" --preset stereo_pinhole --scale 0.1 --duration 0.3
                        --seed 3 --lidar-beams 8 --lidar-columns 128 --threads 2 --depth-maps --lidar-exact
                        --out "${WORK}/ok"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "omnislam-simulate failed (${rc}): ${out}${err}")
endif()
foreach(f rig.yaml camchain.yaml simulation.yaml groundtruth_tum.txt groundtruth_cam0.csv
          groundtruth_cam1.csv mav0/cam0/data.csv mav0/cam1/sensor.yaml mav0/lidar0/data.csv
          mav0/lidar0/sensor.yaml mav0/state_groundtruth_estimate0/data.csv
          mav0/cam0/data/1700000000200000000.png mav0/cam0/depth/1700000000200000000.png
          mav0/lidar0/data/1700000000200000000.bin
          mav0/lidar0/exact/1700000000200000000.bin)
  if(NOT EXISTS "${WORK}/ok/${f}")
    message(FATAL_ERROR "omnislam-simulate did not write ${f}")
  endif()
endforeach()
file(STRINGS "${WORK}/ok/mav0/cam1/data.csv" rows)
list(LENGTH rows n)
if(NOT n EQUAL 4)
  message(FATAL_ERROR "cam1/data.csv has ${n} lines, expected header + 3 frames")
endif()
file(READ "${WORK}/ok/simulation.yaml" sim)
string(FIND "${sim}" "seed: 3" at)
if(at LESS 0)
  message(FATAL_ERROR "simulation.yaml lacks the seed: ${sim}")
endif()

# Each bad invocation must fail and name the option in its message.
function(expect_failure needle)
  execute_process(COMMAND "${SIMULATE}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "omnislam-simulate ${ARGN} succeeded, expected an error")
  endif()
  string(FIND "${out}${err}" "${needle}" at)
  if(at LESS 0)
    message(FATAL_ERROR "omnislam-simulate ${ARGN}: message does not name '${needle}': ${out}${err}")
  endif()
endfunction()
expect_failure("--duration" --duration -1 --out "${WORK}/a")
expect_failure("nopreset" --preset nopreset --out "${WORK}/b")
expect_failure("--scale" --scale 0 --out "${WORK}/c")
expect_failure("${WORK}/missing.yaml" --rig "${WORK}/missing.yaml" --out "${WORK}/d")
expect_failure("--out" --preset stereo_pinhole --scale 0.1 --duration 0.1 --out "${WORK}/ok")
expect_failure("lidar.beams" --lidar-beams 0 --out "${WORK}/e")
expect_failure("trajectory" --trajectory spiral --scale 0.1 --out "${WORK}/f")
expect_failure("--threads" --threads -2 --out "${WORK}/g")
file(WRITE "${WORK}/bad_rig.yaml" "omnislam_rig_version: 1\ncameras: []\n")
expect_failure("bad_rig.yaml" --rig "${WORK}/bad_rig.yaml" --out "${WORK}/h")

# Real-sensor effects: a tiny run with every effect on; rig_true.yaml and
# exposure_gain.csv are written, the LiDAR at its own rate with shifted stamps.
execute_process(COMMAND "${SIMULATE}" --preset stereo_pinhole --scale 0.1 --duration 0.5 --camera-rate 6
                        --lidar-rate 10 --lidar-clock-offset-ms 30 --exposure-steps 0.2 --calib-error
                        --seed 3 --lidar-beams 8 --lidar-columns 128 --threads 2 --out "${WORK}/fx"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "omnislam-simulate with effects failed (${rc}): ${out}${err}")
endif()
foreach(f rig.yaml rig_true.yaml mav0/cam0/exposure_gain.csv mav0/lidar0/data/1700000000030000000.bin
          mav0/lidar0/data/1700000000430000000.bin)
  if(NOT EXISTS "${WORK}/fx/${f}")
    message(FATAL_ERROR "omnislam-simulate with effects did not write ${f}")
  endif()
endforeach()
file(STRINGS "${WORK}/fx/mav0/lidar0/data.csv" rows)
list(LENGTH rows n)
if(NOT n EQUAL 6)
  message(FATAL_ERROR "lidar0/data.csv has ${n} lines, expected header + 5 sweeps at 10 Hz")
endif()
file(READ "${WORK}/fx/rig.yaml" calib)
file(READ "${WORK}/fx/rig_true.yaml" truth)
if(calib STREQUAL truth)
  message(FATAL_ERROR "--calib-error: rig.yaml equals rig_true.yaml")
endif()
expect_failure("--exposure-min" --exposure-steps 1 --exposure-min 0 --out "${WORK}/i")
expect_failure("--calib-error-camera-deg" --calib-error-camera-deg -1 --out "${WORK}/j")
expect_failure("--lidar-clock-offset-ms" --lidar-clock-offset-ms 5000 --scale 0.1 --out "${WORK}/k")
expect_failure("--lidar-rate" --lidar-rate 500 --scale 0.1 --out "${WORK}/l")
file(REMOVE_RECURSE "${WORK}")
