# SPDX-License-Identifier: GPL-3.0-or-later
# Helpers that give every Waymark target the same standard, warnings and layout.

# Warnings are errors for our own code only; third-party headers come in as SYSTEM includes.
function(waymark_set_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor
                              -Wcast-align -Woverloaded-virtual -Werror>)
  # -Wnull-dereference is left out: GCC 12 reports false positives inside libstdc++ streams.
  # GCC 12 at -O3 (release preset) reports -Wrestrict inside libstdc++ for `"text" + std::string`
  # (GCC bug 105329, a false positive fixed in GCC 13); it is kept as a warning there, not an error.
  # Likewise -Wmaybe-uninitialized at -O3 on the std::string members of a value-initialised
  # temporary aggregate (engine/sim/scenario.cc's PatternPlacement{} default): a warning only.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE
      $<$<COMPILE_LANGUAGE:CXX>:-Wno-error=restrict -Wno-error=maybe-uninitialized>)
  endif()
endfunction()

# waymark_add_module(NAME name SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One engine module = one static library `waymark_<name>` with alias `waymark::<name>`.
# Headers are included as "engine/<name>/file.h" from the source root.
function(waymark_add_module)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target waymark_${ARG_NAME})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(waymark::${ARG_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
  target_compile_features(${target} PUBLIC cxx_std_20)
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  waymark_set_warnings(${target})
endfunction()

# waymark_add_gtest(NAME test_name SOURCES ... DEPS ... [LABELS ...])
# A GoogleTest executable whose cases are registered with ctest one by one.
function(waymark_add_gtest)
  if(NOT BUILD_TESTING)
    return()
  endif()
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  waymark_set_warnings(${ARG_NAME})
  gtest_discover_tests(${ARG_NAME}
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    PROPERTIES LABELS "unit;${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT}
    DISCOVERY_TIMEOUT 60)
endfunction()
