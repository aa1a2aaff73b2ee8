# SPDX-License-Identifier: GPL-3.0-or-later
# Experiments: the thesis's measurements re-run on the simulator against ground truth. They use
# the simulator's truth, so they live here and not in the engine; waymark-cli links them for
# `waymark-cli experiment NAME`.
add_library(waymark_experiments STATIC sim_cell.cc handeye_experiment.cc stereo_accuracy_experiment.cc
            rendered_calibration.cc pose_spread.cc)
target_include_directories(waymark_experiments PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(waymark_experiments PUBLIC waymark::workflows waymark::sim
                      PRIVATE nlohmann_json::nlohmann_json)
waymark_set_warnings(waymark_experiments)
# Marker experiments (thesis 5.5): measurement plate, accuracy, clutter.
target_sources(waymark_experiments PRIVATE marker_kits.cc marker_plate.cc
               marker_accuracy_experiment.cc clutter_experiment.cc)
target_link_libraries(waymark_experiments PUBLIC waymark::markers)
waymark_add_gtest(NAME marker_experiments_test SOURCES marker_experiments_test.cc
                  DEPS waymark_experiments)
# Object detection experiment (thesis 5.4) with the LINE-2D baseline (cv::linemod, rgbd module).
target_sources(waymark_experiments PRIVATE object_accuracy_experiment.cc line2d_baseline.cc)
target_link_libraries(waymark_experiments PUBLIC waymark::detection waymark::cad
                      PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_rgbd)
waymark_add_gtest(NAME object_experiments_test SOURCES object_accuracy_experiment_test.cc
                  DEPS waymark_experiments)

# Marker map experiment (thesis 5.6, issue 14): M2O and M2M maps by workflows::MapBuildSession.
target_sources(waymark_experiments PRIVATE map_accuracy_experiment.cc)
target_link_libraries(waymark_experiments PUBLIC waymark::mapping)
