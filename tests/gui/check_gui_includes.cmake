# SPDX-License-Identifier: GPL-3.0-or-later
# The GUI reaches the simulator and the SQLite store only through the one place where the demo
# cell's devices are built (app/common/demo_devices.h) and the store's interface
# (engine/store/store.h): no file under widgets/ or app/gui/ includes engine/sim/... or
# engine/store/sqlite_store.h, and their CMakeLists.txt do not link waymark::sim (issue 12).
#
#   cmake -DSOURCE_DIR=<source root> -P check_gui_includes.cmake    check the tree
#   cmake -DSELF_TEST=ON -DWORK_DIR=<scratch> -P check_gui_includes.cmake
#                                  the check finds violations planted in a scratch tree
cmake_minimum_required(VERSION 3.22)

# Sets `out_var` to the list of "file:line: text" violations under `root`.
function(find_violations root out_var)
  set(violations "")
  file(GLOB_RECURSE sources LIST_DIRECTORIES false
       "${root}/widgets/*.h" "${root}/widgets/*.cc" "${root}/widgets/*.cpp"
       "${root}/app/gui/*.h" "${root}/app/gui/*.cc" "${root}/app/gui/*.cpp")
  foreach(source IN LISTS sources)
    file(STRINGS "${source}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]engine/(sim/|store/sqlite_store\\.h)")
    foreach(line IN LISTS lines)
      file(RELATIVE_PATH relative "${root}" "${source}")
      string(STRIP "${line}" line)
      list(APPEND violations "${relative}: ${line}")
    endforeach()
  endforeach()
  file(GLOB_RECURSE cmake_files LIST_DIRECTORIES false
       "${root}/widgets/CMakeLists.txt" "${root}/app/gui/CMakeLists.txt")
  foreach(cmake_file IN LISTS cmake_files)
    file(STRINGS "${cmake_file}" lines REGEX "waymark::sim([^a-z_]|$)")
    foreach(line IN LISTS lines)
      file(RELATIVE_PATH relative "${root}" "${cmake_file}")
      string(STRIP "${line}" line)
      list(APPEND violations "${relative}: links the simulator: ${line}")
    endforeach()
  endforeach()
  set(${out_var} "${violations}" PARENT_SCOPE)
endfunction()

if(SELF_TEST)
  if(NOT WORK_DIR)
    message(FATAL_ERROR "SELF_TEST needs -DWORK_DIR=<scratch directory>")
  endif()
  file(REMOVE_RECURSE "${WORK_DIR}")
  file(WRITE "${WORK_DIR}/widgets/pages/bad_page.cc" "#include \"engine/sim/scenario.h\"\n")
  file(WRITE "${WORK_DIR}/app/gui/bad.h" "  #include <engine/store/sqlite_store.h>\n")
  file(WRITE "${WORK_DIR}/app/gui/good.cc"
       "#include \"engine/store/store.h\"\n#include \"engine/cad/mesh.h\"\n// engine/sim/x.h\n")
  file(WRITE "${WORK_DIR}/app/gui/CMakeLists.txt" "target_link_libraries(x PRIVATE waymark::sim)\n")
  find_violations("${WORK_DIR}" found)
  list(LENGTH found count)
  if(NOT count EQUAL 3)
    message(FATAL_ERROR "expected 3 planted violations (bad_page.cc, bad.h, CMakeLists.txt), "
                        "found ${count}: ${found}")
  endif()
  message(STATUS "self-test: the check finds the 3 planted violations")
  return()
endif()

if(NOT SOURCE_DIR OR NOT IS_DIRECTORY "${SOURCE_DIR}/widgets")
  message(FATAL_ERROR "give -DSOURCE_DIR=<Waymark source root>, got '${SOURCE_DIR}'")
endif()
find_violations("${SOURCE_DIR}" found)
if(found)
  list(JOIN found "\n  " text)
  message(FATAL_ERROR
    "The GUI must reach the simulator only through app/common/demo_devices.h (the one place where "
    "the demo cell's devices are built) and the store only through engine/store/store.h, but:\n  "
    "${text}")
endif()
message(STATUS "no widgets/ or app/gui/ file includes engine/sim or engine/store/sqlite_store.h")
