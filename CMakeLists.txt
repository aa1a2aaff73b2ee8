# SPDX-License-Identifier: GPL-3.0-or-later
# Waymark: teach-free setup and precise pick/place for mobile manipulators.
cmake_minimum_required(VERSION 3.25)

# VTK's CMake config needs the C language enabled.
project(waymark VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Teach-free setup and visual-servoing pick/place for mobile manipulators")

option(BUILD_GUI "Build the Qt6 desktop application and widgets" ON)
option(BUILD_TESTING "Build unit, integration and GUI tests" ON)
option(WAYMARK_BUILD_BENCHMARKS "Build Google Benchmark programs in tests/bench" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
include(WaymarkCcache)
include(WaymarkDependencies)
include(WaymarkTargets)

if(BUILD_TESTING)
  enable_testing()
  include(GoogleTest)
endif()

add_subdirectory(engine)
add_subdirectory(resources)
if(BUILD_GUI)
  add_subdirectory(translations)
  add_subdirectory(widgets)
endif()
# Experiments live under tests/ (they use the simulator's ground truth) but waymark-cli runs
# them, so they are built with or without BUILD_TESTING.
add_subdirectory(tests/experiments)
add_subdirectory(app)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
add_subdirectory(installer)
