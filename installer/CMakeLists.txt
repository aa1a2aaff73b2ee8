# SPDX-License-Identifier: GPL-3.0-or-later
# Packaging: a Debian package through CPack, with a desktop entry and AppStream metadata.
# `cmake --build build/release --target package` writes waymark_<version>_amd64.deb.
if(BUILD_GUI)
  install(FILES waymark.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES io.waymark.Waymark.metainfo.xml DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
endif()

set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "waymark")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_CONTACT "Waymark engineers <waymark@localhost>")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
include(CPack)
