# SPDX-License-Identifier: GPL-3.0-or-later
# Use ccache for C and C++ when it is installed; builds on 2-core machines need it.
find_program(WAYMARK_CCACHE ccache)
if(WAYMARK_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER "${WAYMARK_CCACHE}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${WAYMARK_CCACHE}")
  message(STATUS "Waymark: compiling through ccache (${WAYMARK_CCACHE})")
endif()
