# SPDX-License-Identifier: GPL-3.0-or-later
# The command-line contract (DESIGN.md): exit 0 on success, 2 on bad input with a message.
add_test(NAME cli.version COMMAND waymark-cli --version)
set_tests_properties(cli.version PROPERTIES LABELS "cli" PASS_REGULAR_EXPRESSION
                     "^waymark ${PROJECT_VERSION}\n$")

add_test(NAME cli.help COMMAND waymark-cli --help)
set_tests_properties(cli.help PROPERTIES LABELS "cli" PASS_REGULAR_EXPRESSION "demo +run the")

# `waymark-cli demo` (README command 1 without a display), quick and tiny, into a temporary store:
# the verdict of every step, the true TCP error section, the store's records afterwards.
add_test(NAME cli.demo_quick
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_quick.sh $<TARGET_FILE:waymark-cli> ${PROJECT_VERSION})
set_tests_properties(cli.demo_quick PROPERTIES LABELS "cli" TIMEOUT 900)
# Its bad input: exit 2 with the option named, before any rendering, nothing created.
add_test(NAME cli.demo_bad_input
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/demo_bad_input.sh $<TARGET_FILE:waymark-cli>)
set_tests_properties(cli.demo_bad_input PROPERTIES LABELS "cli")

# Status codes, checked by a small driver so a wrong code fails the test.
add_test(NAME cli.exit_codes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/exit_codes.sh $<TARGET_FILE:waymark-cli>)
set_tests_properties(cli.exit_codes PROPERTIES LABELS "cli")

# `waymark-cli db`: success, bad input and outside-world failures with their exit codes.
add_test(NAME cli.db_contract
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/db_contract.sh $<TARGET_FILE:waymark-cli>
          ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(cli.db_contract PROPERTIES LABELS "cli")

# The simulator's render command at a small resolution (images, ground truth, scenario used).
add_test(NAME cli.sim_render
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sim_render.sh $<TARGET_FILE:waymark-cli>
          ${PROJECT_SOURCE_DIR}/resources/demo/scenario.json)
set_tests_properties(cli.sim_render PROPERTIES LABELS "cli")
# A tiny hand-eye experiment (640 x 512, 4 poses, perfect robot): the table and the JSON file.
add_test(NAME cli.experiment_handeye
  COMMAND waymark-cli experiment handeye --poses 4 --robot perfect --width 640 --height 512
          --out ${CMAKE_CURRENT_BINARY_DIR}/handeye_experiment.json)
# The drift study (Table 36) at tiny size: 6-pose hand-eye, 3 x 3 grid, rendered and detected.
add_test(NAME cli.experiment_handeye_drift
  COMMAND waymark-cli experiment handeye --study drift --robot default --drift-poses 6
          --grid 3,3 --width 640 --height 512)
set_tests_properties(cli.experiment_handeye_drift PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "Grid 3 x 3, pitch 20 mm, constant orientation: 9 points with A \\(id 5\\) observed")
add_test(NAME cli.experiment_handeye_drift_plate
  COMMAND waymark-cli experiment handeye --study drift --robot perfect --drift-poses 6
          --grid 3,3 --images projected --drift-object plate --width 640 --height 512)
set_tests_properties(cli.experiment_handeye_drift_plate PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "Observed object: calibration plate")
set_tests_properties(cli.experiment_handeye PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "\\| perfect \\| 1 \\| 4 \\| 4 \\| 0\\.0")
# Marker sheet as PDF (engine/markers/sheet_pdf.h; the file's structure is unit-tested there).
add_test(NAME cli.markers_sheet_pdf
  COMMAND waymark-cli markers sheet --type artm-b --ids 5-8 --size-mm 60
          --out ${CMAKE_CURRENT_BINARY_DIR}/markers_sheet.pdf)
set_tests_properties(cli.markers_sheet_pdf PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "wrote .*markers_sheet\\.pdf \\(1 page, 4 markers\\)")
# `waymark-cli sim capture` + `calibrate mono|stereo|handeye` (640 x 512): results against the
# ground truth beside the images, bad input with exit 2.
add_executable(capture_truth_check capture_truth_check.cc)
target_link_libraries(capture_truth_check PRIVATE waymark::calibration nlohmann_json::nlohmann_json)
waymark_set_warnings(capture_truth_check)
add_test(NAME cli.calibrate_contract
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_contract.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:capture_truth_check> ${CMAKE_CURRENT_SOURCE_DIR}/data
          ${PROJECT_SOURCE_DIR}/resources/plates)
set_tests_properties(cli.calibrate_contract PROPERTIES LABELS "cli" TIMEOUT 600)
# Tiny marker experiments (640 x 512): the 5.5 tables with the thesis's rows, and clutter scenes
# without a false detection (exit status 1 on any false marker).
add_test(NAME cli.experiment_marker_accuracy
  COMMAND waymark-cli experiment marker-accuracy --type aruco --width 640 --height 512
          --static 2 --placements 3 --heights 450 --calibration-views 12
          --out ${CMAKE_CURRENT_BINARY_DIR}/marker_accuracy_experiment.json)
set_tests_properties(cli.experiment_marker_accuracy PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "\\| sim \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\|")
# A small map experiment (thesis 5.6; 1280 x 1024, 4 views of 2 grabs, projected hand-eye): every
# table of both maps, the bad-view cases and the moved marker (their targets are for full runs).
add_test(NAME cli.experiment_map_accuracy_quick
  COMMAND waymark-cli experiment map-accuracy --quick
          --scenario ${PROJECT_SOURCE_DIR}/resources/demo/scenario.json
          --m2m-scenario ${PROJECT_SOURCE_DIR}/resources/scenarios/m2m_fpm.json
          --out ${CMAKE_CURRENT_BINARY_DIR}/map_accuracy_experiment.json)
set_tests_properties(cli.experiment_map_accuracy_quick PROPERTIES LABELS "cli" TIMEOUT 1200
  PASS_REGULAR_EXPRESSION "M2O map.*Table 30.*Targets \\(issue 14\\)")
add_test(NAME cli.experiment_marker_clutter
  COMMAND waymark-cli experiment marker-clutter --scenes 3 --width 320 --height 256)
set_tests_properties(cli.experiment_marker_clutter PROPERTIES LABELS "cli")
# Every command and subcommand takes --help / -h: its usage, exit 0 (app/cli/args.h).
add_test(NAME cli.help_everywhere
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/help_everywhere.sh $<TARGET_FILE:waymark-cli>)
set_tests_properties(cli.help_everywhere PROPERTIES LABELS "cli")
# `markers detect` for every marker type (markers::MakeDetector) on simulator-rendered pairs,
# stereo and monocular, against the true pose; ids and bad input.
add_executable(marker_pair_tool marker_pair_tool.cc)
target_link_libraries(marker_pair_tool PRIVATE waymark::sim waymark::markers waymark::calibration
                      nlohmann_json::nlohmann_json)
waymark_set_warnings(marker_pair_tool)
add_test(NAME cli.markers_detect
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/markers_detect.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:marker_pair_tool>)
set_tests_properties(cli.markers_detect PROPERTIES LABELS "cli" TIMEOUT 300)
# `markers detect --images DIR [--calibration RIG.json]` on a two-view capture rendered from a
# scenario with the apriltag, aruco and qrcm kinds, against the ground truth; bad input.
add_test(NAME cli.markers_detect_images
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/markers_images.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:marker_pair_tool> ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(cli.markers_detect_images PROPERTIES LABELS "cli" TIMEOUT 600)
# scripts/check-format on misformatted and formatted temporary files (exit codes, list, --fix).
add_test(NAME scripts.check_format
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(scripts.check_format PROPERTIES LABELS "scripts")
# `waymark-cli calibrate handeye --db PATH [--activate]` (640 x 512): the hand-eye session on a
# simulated capture with an estimated stereo calibration, saved into the store, `db info`.
add_test(NAME cli.calibrate_handeye_contract
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/calibrate_handeye_contract.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:capture_truth_check> ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(cli.calibrate_handeye_contract PROPERTIES LABELS "cli" TIMEOUT 600)
# `waymark-cli cad info` on the demo part (OBJ) and on STEP parts written by OCCT in mm and in
# metres (cad_step_writer): extent, holes, feature hole, JSON; bad input exits 2.
add_executable(cad_step_writer cad_step_writer.cc ${PROJECT_SOURCE_DIR}/engine/cad/step_test_util.cc)
target_include_directories(cad_step_writer PRIVATE ${PROJECT_SOURCE_DIR})
target_include_directories(cad_step_writer SYSTEM PRIVATE ${OpenCASCADE_INCLUDE_DIR})
target_link_libraries(cad_step_writer PRIVATE Eigen3::Eigen TKSTEP TKXSBase TKPrim TKBO TKFillet
                      TKTopAlgo TKBRep TKG3d TKMath TKernel)
waymark_set_warnings(cad_step_writer)
add_test(NAME cli.cad_info
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cad_info.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:cad_step_writer> ${PROJECT_SOURCE_DIR}/resources/demo/demo_part_cad.obj)
set_tests_properties(cli.cad_info PROPERTIES LABELS "cli")

# Object experiment (thesis 5.4), quick mode (quarter resolution, 3 grabs): the report's
# structure and finite numbers, not its values.
add_test(NAME cli.experiment_object_accuracy_quick
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/object_accuracy_quick.sh $<TARGET_FILE:waymark-cli>)
set_tests_properties(cli.experiment_object_accuracy_quick PROPERTIES LABELS "cli" TIMEOUT 900)
# `waymark-cli detect object`: bad input (exit 2, before any shape model is built).
add_test(NAME cli.detect_object_bad_input
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/detect_object_bad_input.sh $<TARGET_FILE:waymark-cli>
          ${PROJECT_SOURCE_DIR}/resources/demo/demo_part_cad.obj)
set_tests_properties(cli.detect_object_bad_input PROPERTIES LABELS "cli")
# `waymark-cli sim capture --kind map` (320 x 256): the simulated robot through the map views of
# the demo workstation, K pairs per view (engine/workflows/map_build_session.h PlanMapViews).
add_test(NAME cli.sim_capture_map
  COMMAND waymark-cli sim capture --scenario ${PROJECT_SOURCE_DIR}/resources/demo/scenario.json
          --out ${CMAKE_CURRENT_BINARY_DIR}/sim_capture_map --kind map --views 3 --grabs 2
          --width 320 --height 256)
set_tests_properties(cli.sim_capture_map PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "rendered 3 map views of 2 pairs each \\(4 markers, part 'demo_part'\\)")

# `waymark-cli job run` (640 x 512, projected observer): bad input exits 2; a pick-place from a
# fixture store (labelled truth calibrations, maps built from projected points) exits 0.
add_executable(job_store_fixture job_store_fixture.cc)
target_link_libraries(job_store_fixture PRIVATE waymark::workflows waymark::store)
waymark_set_warnings(job_store_fixture)
add_test(NAME cli.job_run_contract
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/job_run.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:job_store_fixture> ${PROJECT_SOURCE_DIR}/resources/demo/scenario.json)
set_tests_properties(cli.job_run_contract PROPERTIES LABELS "cli" TIMEOUT 300)

# `waymark-cli map build|show|check` (issue 14) at 640 x 512 on four ArUco markers (M2M): the live
# run through the simulated robot and cameras into a new store, the archive on rebuild, show,
# check (holds; a marker moved by 5 mm is named, exit 1) and bad input (exit 2).
add_executable(map_cell_tool map_cell_tool.cc)
target_link_libraries(map_cell_tool PRIVATE waymark::sim waymark::calibration
                      nlohmann_json::nlohmann_json)
waymark_set_warnings(map_cell_tool)
add_test(NAME cli.map_contract
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/map_contract.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:map_cell_tool> ${CMAKE_CURRENT_SOURCE_DIR}/data)
set_tests_properties(cli.map_contract PROPERTIES LABELS "cli" TIMEOUT 600)
add_test(NAME cli.map_bad_input
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/map_contract.sh $<TARGET_FILE:waymark-cli>
          $<TARGET_FILE:map_cell_tool> ${CMAKE_CURRENT_SOURCE_DIR}/data bad-input)
set_tests_properties(cli.map_bad_input PROPERTIES LABELS "cli")
