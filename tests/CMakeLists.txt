# SPDX-License-Identifier: GPL-3.0-or-later
# Cross-module tests: command-line contract, GUI tests under Xvfb, benchmarks. Unit tests live
# beside the code they test.
add_subdirectory(cli)
add_subdirectory(integration)
if(BUILD_GUI)
  add_subdirectory(gui)
endif()
if(WAYMARK_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
