# SPDX-License-Identifier: GPL-3.0-or-later
# Google Benchmark programs: each times our code and a baseline in the same run.
# `ctest -L bench` runs them briefly as smoke tests; run the binaries directly for real figures.
add_executable(geometry_bench geometry_bench.cc)
target_link_libraries(geometry_bench PRIVATE waymark::geometry benchmark::benchmark)
waymark_set_warnings(geometry_bench)
add_test(NAME bench.geometry COMMAND geometry_bench --benchmark_min_time=0.01)
set_tests_properties(bench.geometry PROPERTIES LABELS "bench")

add_executable(robot_bench robot_bench.cc)
target_link_libraries(robot_bench PRIVATE waymark::robot benchmark::benchmark)
waymark_set_warnings(robot_bench)
add_test(NAME bench.robot COMMAND robot_bench --benchmark_min_time=0.01)
set_tests_properties(bench.robot PROPERTIES LABELS "bench")

add_executable(store_bench store_bench.cc)
target_link_libraries(store_bench PRIVATE waymark::store waymark::workflows waymark::mapping
                      SQLite::SQLite3 benchmark::benchmark)
waymark_set_warnings(store_bench)
add_test(NAME bench.store COMMAND store_bench --benchmark_min_time=0.01)
set_tests_properties(bench.store PROPERTIES LABELS "bench")

add_executable(render_bench render_bench.cc)
target_link_libraries(render_bench PRIVATE waymark::sim benchmark::benchmark)
waymark_set_warnings(render_bench)
# Smoke run only (320 x 256); the full-size pair is run by hand (see the file's comment).
add_test(NAME bench.render COMMAND render_bench --benchmark_filter=/320/ --benchmark_min_time=0.01)
set_tests_properties(bench.render PROPERTIES LABELS "bench")

add_executable(stereo_calibration_bench stereo_calibration_bench.cc)
target_link_libraries(stereo_calibration_bench PRIVATE waymark_experiments opencv_core
                      opencv_calib3d opencv_features2d)
waymark_set_warnings(stereo_calibration_bench)
# Smoke run only (1280 x 1024, 8 views); the full-size comparison is run by hand (see the file).
add_test(NAME bench.stereo_calibration
  COMMAND stereo_calibration_bench --width 1280 --height 1024 --views 8)
set_tests_properties(bench.stereo_calibration PROPERTIES LABELS "bench" TIMEOUT 300)
add_executable(marker_bench marker_bench.cc)
target_link_libraries(marker_bench PRIVATE waymark_experiments benchmark::benchmark)
waymark_set_warnings(marker_bench)
# Smoke run only (1280 x 1024: the FPM detector needs sub-marker discs of ~40 px); the full-size pair is run
# by hand (see the file's comment). Fails when a detector misses one of the four plate markers.
add_test(NAME bench.marker COMMAND marker_bench --benchmark_filter=/1280 --benchmark_min_time=0.01)
set_tests_properties(bench.marker PROPERTIES LABELS "bench")

add_executable(board_detection_bench board_detection_bench.cc)
target_link_libraries(board_detection_bench PRIVATE waymark::calibration waymark::sim opencv_core
                      opencv_imgproc opencv_calib3d benchmark::benchmark)
waymark_set_warnings(board_detection_bench)
# Smoke run only (6 VGA views); run the binary by hand for the figures (30 views, see the file).
add_test(NAME bench.board_detection
  COMMAND board_detection_bench --views=6 --benchmark_min_time=0.01)
set_tests_properties(bench.board_detection PROPERTIES LABELS "bench" TIMEOUT 300)

add_executable(refinement_bench refinement_bench.cc)
target_link_libraries(refinement_bench PRIVATE waymark::detection waymark::sim opencv_core
                      opencv_imgproc benchmark::benchmark)
waymark_set_warnings(refinement_bench)
# Smoke run only (640 x 512); the full-size figures are run by hand (see the file's comment).
add_test(NAME bench.refinement
  COMMAND refinement_bench --benchmark_filter=/640 --benchmark_min_time=0.01)
set_tests_properties(bench.refinement PROPERTIES LABELS "bench")

add_executable(mapping_bench mapping_bench.cc)
target_link_libraries(mapping_bench PRIVATE waymark::mapping benchmark::benchmark)
waymark_set_warnings(mapping_bench)
# Target (issue 14): the object pose from a map given the marker detections <= 1 ms.
add_test(NAME bench.mapping COMMAND mapping_bench --benchmark_min_time=0.01)
set_tests_properties(bench.mapping PROPERTIES LABELS "bench")

add_executable(shape_model_bench shape_model_bench.cc)
target_link_libraries(shape_model_bench PRIVATE waymark::detection waymark::cad)
waymark_set_warnings(shape_model_bench)
# Smoke run only (640 x 512, quarter focal length); the full-size build is run by hand.
add_test(NAME bench.shape_model
  COMMAND shape_model_bench --width 640 --height 512 --focal 625 --levels 3)
set_tests_properties(bench.shape_model PROPERTIES LABELS "bench" TIMEOUT 300)

add_executable(shape_search_bench shape_search_bench.cc)
target_link_libraries(shape_search_bench PRIVATE waymark::detection waymark::sim benchmark::benchmark)
waymark_set_warnings(shape_search_bench)
# Smoke run only (640 x 512); the full-size figures are run by hand (see the file's comment).
add_test(NAME bench.shape_search
  COMMAND shape_search_bench --width 640 --benchmark_min_time=0.01)
set_tests_properties(bench.shape_search PROPERTIES LABELS "bench" TIMEOUT 600)

add_executable(object_detection_bench object_detection_bench.cc)
target_link_libraries(object_detection_bench PRIVATE waymark_experiments benchmark::benchmark)
waymark_set_warnings(object_detection_bench)
# Smoke run only (640 x 512); the full-size figures are run by hand (see the file's comment).
add_test(NAME bench.object_detection
  COMMAND object_detection_bench --benchmark_filter=/640/ --benchmark_min_time=0.01)
set_tests_properties(bench.object_detection PROPERTIES LABELS "bench" TIMEOUT 600)
