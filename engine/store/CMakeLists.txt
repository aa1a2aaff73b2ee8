# SPDX-License-Identifier: GPL-3.0-or-later
# engine/store: the SQLite store. sqlite3 and nlohmann_json are private: no header of this
# module exposes them.
waymark_add_module(NAME store
  SOURCES records.cc content_hash.cc image_files.cc sqlite_impl.cc migrations.cc sqlite_store.cc
          map_exchange.cc
  PUBLIC_DEPS waymark::geometry
  PRIVATE_DEPS SQLite::SQLite3 nlohmann_json::nlohmann_json)

# Tests open databases directly with sqlite3 to damage them, downgrade them or inspect them.
waymark_add_gtest(NAME store_test
  SOURCES content_hash_test.cc records_test.cc store_test.cc map_exchange_test.cc
          store_fault_test.cc store_concurrency_test.cc migration_test.cc store_test_util.cc
  DEPS waymark::store SQLite::SQLite3)
if(TARGET store_test)  # tests are not built with BUILD_TESTING=OFF
  target_compile_definitions(store_test PRIVATE
    WAYMARK_STORE_FIXTURE_DIR="${PROJECT_SOURCE_DIR}/tests/store/fixtures")
endif()

# The crash test: 200 SIGKILLs of a writer child; its own executable so it runs alone.
waymark_add_gtest(NAME store_crash_test
  SOURCES store_crash_test.cc store_test_util.cc
  DEPS waymark::store SQLite::SQLite3
  TIMEOUT 400)  # ~30 s in the default build; several times that under sanitizers
