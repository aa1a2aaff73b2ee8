# SPDX-License-Identifier: GPL-3.0-or-later
# Every third-party dependency is found here, through CMake config files or pkg-config.
# scripts/install-deps installs the matching Debian 12 packages.

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(assimp 5.2 REQUIRED)  # CAD meshes (STL/OBJ/PLY) for the simulator and detection
# STEP import (engine/cad/step_import.cc, linked privately, modelling and data-exchange toolkits
# only: the visualisation ones bring X11/OpenGL). Debian 12: 7.6, libocct-*-dev.
find_package(OpenCASCADE REQUIRED CONFIG)  # its version file accepts only exact versions

# Only the OpenCV modules DESIGN.md allows. highgui, ccalib and cvv pull Qt5 into the process
# on Debian 12 and crash a Qt6 application: they are never linked.
set(WAYMARK_OPENCV_MODULES core imgproc imgcodecs calib3d features2d flann objdetect aruco rgbd
    ximgproc)
find_package(OpenCV 4.6 REQUIRED COMPONENTS ${WAYMARK_OPENCV_MODULES})
set(WAYMARK_OPENCV_LIBS "")
foreach(module IN LISTS WAYMARK_OPENCV_MODULES)
  list(APPEND WAYMARK_OPENCV_LIBS opencv_${module})
endforeach()

pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)  # AprilTag 3 marker baseline

if(BUILD_GUI)
  find_package(Qt6 6.4 REQUIRED COMPONENTS Core Gui Widgets OpenGL OpenGLWidgets Test
               LinguistTools)
  # Only the components below: Debian's VTK Qt integration is built for Qt5 and must not be
  # listed (the 3D view hosts a generic OpenGL render window in a Qt6 widget instead).
  set(WAYMARK_VTK_COMPONENTS
      CommonCore CommonDataModel CommonTransforms CommonExecutionModel
      FiltersCore FiltersGeneral FiltersSources FiltersModeling
      RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation
      InteractionStyle InteractionWidgets IOGeometry
      RenderingUI)  # vtkGenericRenderWindowInteractor (the Qt6 3D view's interactor)
  find_package(VTK 9.1 REQUIRED COMPONENTS ${WAYMARK_VTK_COMPONENTS})
endif()

if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  if(WAYMARK_BUILD_BENCHMARKS)
    find_package(benchmark REQUIRED)
  endif()
endif()

# Versions of what this build was made with, printed by `waymark-cli demo` and the About dialog.
set(WAYMARK_DEP_EIGEN "${Eigen3_VERSION}")
set(WAYMARK_DEP_CERES "${Ceres_VERSION}")
set(WAYMARK_DEP_OPENCV "${OpenCV_VERSION}")
set(WAYMARK_DEP_SQLITE "${SQLite3_VERSION}")
set(WAYMARK_DEP_ARAVIS "${ARAVIS_VERSION}")
set(WAYMARK_DEP_JSON "${nlohmann_json_VERSION}")
set(WAYMARK_DEP_ASSIMP "${assimp_VERSION}")
if(BUILD_GUI)
  set(WAYMARK_DEP_QT "${Qt6_VERSION}")
  set(WAYMARK_DEP_VTK "${VTK_VERSION}")
else()
  set(WAYMARK_DEP_QT "not built")
  set(WAYMARK_DEP_VTK "not built")
endif()
