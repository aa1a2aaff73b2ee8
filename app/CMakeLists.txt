# SPDX-License-Identifier: GPL-3.0-or-later
# Executables: waymark-cli (headless) and waymark (GUI). Wiring only; logic lives in engine/.
add_subdirectory(common)
add_subdirectory(cli)
if(BUILD_GUI)
  add_subdirectory(gui)
endif()
