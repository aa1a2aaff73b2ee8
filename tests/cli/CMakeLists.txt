# SPDX-License-Identifier: GPL-3.0-or-later
# The command-line contract (DESIGN.md): exit 0 on success, 2 on bad input with a message.
add_test(NAME cli.version COMMAND waymark-cli --version)
set_tests_properties(cli.version PROPERTIES LABELS "cli" PASS_REGULAR_EXPRESSION
                     "^waymark ${PROJECT_VERSION}\n$")

add_test(NAME cli.help COMMAND waymark-cli --help)
set_tests_properties(cli.help PROPERTIES LABELS "cli" PASS_REGULAR_EXPRESSION "demo +run the")

add_test(NAME cli.demo COMMAND waymark-cli demo)
set_tests_properties(cli.demo PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "Waymark ${PROJECT_VERSION} \\(headless demo\\).*Ceres Solver: [0-9].*Markers \\(4\\)")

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
set_tests_properties(cli.experiment_handeye PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "\\| perfect \\| 4 \\| 4 \\| 0\\.0")
# Tiny marker experiments (640 x 512): the 5.5 tables with the thesis's rows, and clutter scenes
# without a false detection (exit status 1 on any false marker).
add_test(NAME cli.experiment_marker_accuracy
  COMMAND waymark-cli experiment marker-accuracy --type aruco --width 640 --height 512
          --static 2 --placements 3 --heights 450
          --out ${CMAKE_CURRENT_BINARY_DIR}/marker_accuracy_experiment.json)
set_tests_properties(cli.experiment_marker_accuracy PROPERTIES LABELS "cli"
  PASS_REGULAR_EXPRESSION "\\| sim \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\|")
add_test(NAME cli.experiment_marker_clutter
  COMMAND waymark-cli experiment marker-clutter --scenes 3 --width 320 --height 256)
set_tests_properties(cli.experiment_marker_clutter PROPERTIES LABELS "cli")
