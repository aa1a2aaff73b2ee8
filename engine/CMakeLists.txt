# SPDX-License-Identifier: GPL-3.0-or-later
# The engine: pure C++20, no Qt. One folder and one target per module; dependencies point down
# (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(store)
