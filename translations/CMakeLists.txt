# SPDX-License-Identifier: GPL-3.0-or-later
# Qt Linguist translations. `translations/update-translations` refreshes the .ts files from the
# sources (lupdate, plus a fix for C++17 nested namespaces that lupdate 6.4 does not parse; the
# plain `update_translations` target would file messages under unqualified contexts). The build
# compiles them to .qm (lrelease) and embeds them under :/i18n.
set(WAYMARK_TS_FILES
    ${CMAKE_CURRENT_SOURCE_DIR}/waymark_de.ts
    ${CMAKE_CURRENT_SOURCE_DIR}/waymark_en.ts
    CACHE INTERNAL "Waymark translation sources")

function(waymark_add_translations target)
  qt_add_translations(${target} TS_FILES ${WAYMARK_TS_FILES} RESOURCE_PREFIX /i18n)
endfunction()
