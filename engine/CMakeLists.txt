# SPDX-License-Identifier: GPL-3.0-or-later
# The engine: pure C++20, no Qt. One folder and one target per module; dependencies point down
# (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(pattern)
add_subdirectory(store)
add_subdirectory(robot)
add_subdirectory(cad)
add_subdirectory(camera)
add_subdirectory(calibration)
add_subdirectory(markers)
add_subdirectory(detection)
add_subdirectory(mapping)
add_subdirectory(sim)
add_subdirectory(servoing)
add_subdirectory(workflows)

