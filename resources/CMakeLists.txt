# SPDX-License-Identifier: GPL-3.0-or-later
# Data files: the demo workstation (and, with the simulator, its scenario and CAD parts).
install(DIRECTORY demo DESTINATION ${CMAKE_INSTALL_DATADIR}/waymark)
# Scenarios of the experiments beyond the demo (the M2M map of thesis 5.6, Figure 119).
install(DIRECTORY scenarios DESTINATION ${CMAKE_INSTALL_DATADIR}/waymark)
