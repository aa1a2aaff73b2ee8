# SPDX-License-Identifier: GPL-3.0-or-later
# Qt6 widgets: image views with overlays, view3d/ (VTK host), wizard pages, job panel, history
# browser, charts. They reach the engine through workflows/ sessions and value types only.
set(CMAKE_AUTOMOC ON)
add_subdirectory(view3d)
add_library(waymark_widgets STATIC
  about_dialog.cc about_dialog.h
  camera_view/image_overlay.h camera_view/image_overlay.cc
  camera_view/display_image.h camera_view/display_image.cc
  camera_view/pattern_camera_pair.h camera_view/pattern_camera_pair.cc
  camera_view/live_frame_source.h camera_view/live_frame_source.cc
  camera_view/image_view.h camera_view/image_view.cc
  camera_view/stereo_camera_view.h camera_view/stereo_camera_view.cc
  pages/planned_notice.h pages/planned_notice.cc
  pages/workstations_page.h pages/workstations_page.cc
  pages/calibration_page.h pages/calibration_page.cc
  pages/maps_page.h pages/maps_page.cc
  pages/jobs_page.h pages/jobs_page.cc
  pages/history_page.h pages/history_page.cc
  settings/app_settings.h settings/app_settings.cc
  settings/language.h settings/language.cc
  settings/settings_dialog.h settings/settings_dialog.cc)
add_library(waymark::widgets ALIAS waymark_widgets)
target_include_directories(waymark_widgets PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(waymark_widgets PUBLIC Qt6::Widgets waymark::view3d waymark::geometry
                      Threads::Threads PRIVATE waymark::core waymark::store)
waymark_set_warnings(waymark_widgets)
# The compiled translations (:/i18n/waymark_<lang>.qm) travel with the widgets, so the app and
# every GUI test that links them can switch language.
waymark_add_translations(waymark_widgets)

waymark_add_gtest(NAME widgets_test
  SOURCES camera_view/image_overlay_test.cc camera_view/display_image_test.cc
          camera_view/pattern_camera_pair_test.cc settings/app_settings_test.cc
  DEPS waymark::widgets)
