# SPDX-License-Identifier: GPL-3.0-or-later
# Data files: the demo workstation (and, with the simulator, its scenario and CAD parts).
install(DIRECTORY demo DESTINATION ${CMAKE_INSTALL_DATADIR}/waymark)
