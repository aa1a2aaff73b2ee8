// SPDX-License-Identifier: GPL-3.0-or-later
// Faults of the outside world: a full disk (max_page_count), a read-only database, a missing
// directory, a newer schema, damaged and foreign files, a lock held too long. Each gives a
// clear error of the documented kind and loses nothing that was committed; damaged files are
// never written to.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "engine/core/errors.h"
#include "engine/store/sqlite_store.h"
#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

using testing::TempDir;

struct Failure {
  EnvironmentKind kind = EnvironmentKind::kOther;
  std::string message;
};

Failure EnvironmentFailure(const std::function<void()>& f) {
  try {
    f();
  } catch (const EnvironmentError& error) {
    return {error.kind(), error.what()};
  }
  ADD_FAILURE() << "no EnvironmentError thrown";
  return {};
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A database with a few maps, closed; returns the maps as saved.
std::vector<MapRecord> WriteSampleDatabase(const std::filesystem::path& file, int maps,
                                           int observations) {
  auto store = OpenSqliteStore(file);
  std::mt19937_64 rng(5);
  const auto setup = testing::AddSampleSetup(*store, 3, "station");
  std::vector<MapRecord> saved;
  for (int i = 0; i < maps; ++i) {
    saved.push_back(testing::MakeSampleMap(setup, rng, 5, observations));
    saved.back().id = store->SaveMap(saved.back());
  }
  return saved;
}

void ExpectMapsIntact(Store& store, const std::vector<MapRecord>& maps) {
  for (const auto& map : maps) {
    const auto back = store.Map(map.id);
    ASSERT_TRUE(back) << "map " << map.id << " lost";
    testing::ExpectSameMap(map, *back);
  }
}

TEST(StoreFaults, DiskFullRollsBackTheMapAndKeepsEarlierOnes) {
  TempDir dir;
  SqliteStoreOptions options;
  options.max_page_count = 60;  // 60 pages of 4 KiB: room for the schema and a few maps
  auto store = OpenSqliteStore(dir / "w.db", options);
  std::mt19937_64 rng(11);
  const auto setup = testing::AddSampleSetup(*store, 4, "station");
  std::vector<MapRecord> saved;
  Failure failure;
  for (int i = 0; i < 100 && failure.message.empty(); ++i) {
    MapRecord map = testing::MakeSampleMap(setup, rng, 10, 350);
    try {
      map.id = store->SaveMap(map);
      saved.push_back(map);
    } catch (const EnvironmentError& error) {
      failure = {error.kind(), error.what()};
    }
  }
  ASSERT_FALSE(failure.message.empty()) << "the size limit was never reached";
  EXPECT_GE(saved.size(), 1u);
  EXPECT_EQ(failure.kind, EnvironmentKind::kFileSystem);
  EXPECT_TRUE(Contains(failure.message, "full")) << failure.message;
  EXPECT_TRUE(Contains(failure.message, "nothing was written")) << failure.message;
  // The store stays usable: small writes that fit still succeed, reads see every saved map.
  EXPECT_EQ(store->Info().maps, static_cast<std::int64_t>(saved.size()));
  ExpectMapsIntact(*store, saved);
  store.reset();
  auto reopened = OpenSqliteStore(dir / "w.db");
  EXPECT_TRUE(reopened->Check().ok);
  ExpectMapsIntact(*reopened, saved);
  EXPECT_EQ(reopened->Info().maps, static_cast<std::int64_t>(saved.size()));
  EXPECT_NO_THROW(reopened->SaveMap(testing::MakeSampleMap(setup, rng, 10, 350)));
}

TEST(StoreFaults, ReadOnlyOpenReadsAndRefusesWrites) {
  TempDir dir;
  const auto maps = WriteSampleDatabase(dir / "w.db", 2, 10);
  SqliteStoreOptions options;
  options.read_only = true;
  auto store = OpenSqliteStore(dir / "w.db", options);
  ExpectMapsIntact(*store, maps);
  const Failure failure = EnvironmentFailure([&] {
    store->AddWorkstation({WorkstationId(), "new", "", TimePoint{}});
  });
  EXPECT_EQ(failure.kind, EnvironmentKind::kFileSystem);
  EXPECT_TRUE(Contains(failure.message, "read-only")) << failure.message;
  const Failure map_failure = EnvironmentFailure([&] { store->DeleteMap(maps[0].id); });
  EXPECT_EQ(map_failure.kind, EnvironmentKind::kFileSystem);
  store.reset();
  auto writable = OpenSqliteStore(dir / "w.db");
  ExpectMapsIntact(*writable, maps);
  EXPECT_EQ(writable->Workstations().size(), 1u);
}

// Permission bits bind only non-root users; as root (CI) the open runs in a child process that
// has dropped to the unprivileged user "nobody" (uid/gid 65534).
TEST(StoreFaults, WriteProtectedFileIsReportedAtOpen) {
  TempDir dir;
  const auto maps = WriteSampleDatabase(dir / "w.db", 1, 5);
  std::filesystem::permissions(
      dir.path(), std::filesystem::perms::owner_all | std::filesystem::perms::group_read |
                      std::filesystem::perms::group_exec | std::filesystem::perms::others_read |
                      std::filesystem::perms::others_exec);
  std::filesystem::permissions(dir / "w.db", std::filesystem::perms::owner_read |
                                                 std::filesystem::perms::group_read |
                                                 std::filesystem::perms::others_read);
  auto open_and_classify = [&]() -> int {
    try {
      OpenSqliteStore(dir / "w.db");
      return 10;  // opened writable: wrong
    } catch (const EnvironmentError& error) {
      const bool clear = error.kind() == EnvironmentKind::kFileSystem &&
                         Contains(error.what(), "can only be opened read-only");
      return clear ? 0 : 11;
    } catch (...) {
      return 12;
    }
  };
  int result = -1;
  if (::geteuid() == 0) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(13);
      ::_exit(open_and_classify());
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status));
    result = WEXITSTATUS(status);
  } else {
    result = open_and_classify();
  }
  EXPECT_EQ(result, 0) << "10 = opened writable, 11 = unclear error, 12 = other exception, "
                          "13 = could not drop privileges";
  std::filesystem::permissions(dir / "w.db", std::filesystem::perms::owner_all);
  ExpectMapsIntact(*OpenSqliteStore(dir / "w.db"), maps);
}

TEST(StoreFaults, MissingDirectoryIsNamedAndNotCreated) {
  TempDir dir;
  const Failure failure =
      EnvironmentFailure([&] { OpenSqliteStore(dir / "no" / "such" / "w.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kFileSystem);
  EXPECT_TRUE(Contains(failure.message, (dir / "no" / "such").string())) << failure.message;
  EXPECT_TRUE(Contains(failure.message, "does not exist")) << failure.message;
  EXPECT_FALSE(std::filesystem::exists(dir / "no"));
}

TEST(StoreFaults, MissingFileWithoutCreateIsReported) {
  TempDir dir;
  SqliteStoreOptions options;
  options.create_if_missing = false;
  const Failure failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "w.db", options); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kFileSystem);
  EXPECT_TRUE(Contains(failure.message, "there is no database")) << failure.message;
  EXPECT_FALSE(std::filesystem::exists(dir / "w.db"));
}

TEST(StoreFaults, NewerSchemaIsRefusedAndLeftUntouched) {
  TempDir dir;
  const auto maps = WriteSampleDatabase(dir / "w.db", 1, 5);
  testing::ExecuteRaw(dir / "w.db", "PRAGMA user_version = 99");
  const auto before = testing::ReadFileBytes(dir / "w.db");
  const Failure failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "w.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kDatabase);
  EXPECT_TRUE(Contains(failure.message, "schema version 99")) << failure.message;
  EXPECT_TRUE(Contains(failure.message, "newer than this program understands (" +
                                            std::to_string(kSchemaVersion) + ")"))
      << failure.message;
  EXPECT_EQ(testing::ReadFileBytes(dir / "w.db"), before);
  // Back at this program's version the data is all there.
  testing::ExecuteRaw(dir / "w.db", "PRAGMA user_version = " + std::to_string(kSchemaVersion));
  ExpectMapsIntact(*OpenSqliteStore(dir / "w.db"), maps);
}

TEST(StoreFaults, TruncatedFileIsDetectedAndNeverOverwritten) {
  TempDir dir;
  WriteSampleDatabase(dir / "w.db", 20, 60);
  const auto size = std::filesystem::file_size(dir / "w.db");
  ASSERT_GT(size, 16u * 4096u);
  std::filesystem::resize_file(dir / "w.db", size / 2);
  const auto before = testing::ReadFileBytes(dir / "w.db");
  const Failure failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "w.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kDatabase);
  EXPECT_TRUE(Contains(failure.message, "damaged")) << failure.message;
  EXPECT_TRUE(Contains(failure.message, "left untouched")) << failure.message;
  EXPECT_EQ(testing::ReadFileBytes(dir / "w.db"), before);
  EXPECT_FALSE(std::filesystem::exists(dir / "w.db-wal"));
}

TEST(StoreFaults, OverwrittenPageIsDetectedByQuickCheck) {
  TempDir dir;
  WriteSampleDatabase(dir / "w.db", 20, 60);
  {
    std::fstream file(dir / "w.db", std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(8 * 4096);  // the b-tree page header of page 9
    const std::string garbage(2000, '\x5a');
    file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  const auto before = testing::ReadFileBytes(dir / "w.db");
  const Failure failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "w.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kDatabase);
  EXPECT_TRUE(Contains(failure.message, "damaged")) << failure.message;
  EXPECT_EQ(testing::ReadFileBytes(dir / "w.db"), before);
}

TEST(StoreFaults, GarbageAndForeignFilesAreRefused) {
  TempDir dir;
  {
    std::mt19937_64 rng(3);
    const auto bytes = testing::RandomBytes(rng, 8192);
    std::ofstream(dir / "garbage.db", std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), 8192);
  }
  const auto before = testing::ReadFileBytes(dir / "garbage.db");
  Failure failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "garbage.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kDatabase);
  EXPECT_TRUE(Contains(failure.message, "damaged")) << failure.message;
  EXPECT_EQ(testing::ReadFileBytes(dir / "garbage.db"), before);

  std::ofstream(dir / "other.db").close();
  testing::ExecuteRaw(dir / "other.db", "PRAGMA application_id = 42; CREATE TABLE t(x);");
  failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "other.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kDatabase);
  EXPECT_TRUE(Contains(failure.message, "another program")) << failure.message;

  std::filesystem::create_directory(dir / "adir.db");
  failure = EnvironmentFailure([&] { OpenSqliteStore(dir / "adir.db"); });
  EXPECT_EQ(failure.kind, EnvironmentKind::kFileSystem);
}

TEST(StoreFaults, LockHeldLongerThanTheBusyTimeoutIsAClearError) {
  TempDir dir;
  const auto maps = WriteSampleDatabase(dir / "w.db", 1, 5);
  SqliteStoreOptions options;
  options.busy_timeout_ms = 200;
  auto holder = OpenSqliteStore(dir / "w.db");
  auto waiter = OpenSqliteStore(dir / "w.db", options);
  Failure failure;
  const auto start = std::chrono::steady_clock::now();
  holder->Atomically([&] {
    holder->AddWorkstation({WorkstationId(), "held", "", TimePoint{}});
    failure = EnvironmentFailure([&] {
      waiter->AddWorkstation({WorkstationId(), "waiting", "", TimePoint{}});
    });
  });
  const double waited_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(failure.kind, EnvironmentKind::kDatabase);
  EXPECT_TRUE(Contains(failure.message, "locked")) << failure.message;
  EXPECT_GE(waited_ms, 190.0);  // it did wait for the busy timeout first
  // Readers are never blocked by the writer (WAL), and the committed data is intact.
  ExpectMapsIntact(*waiter, maps);
  EXPECT_TRUE(waiter->WorkstationByName("held"));
  EXPECT_FALSE(waiter->WorkstationByName("waiting"));
  EXPECT_NO_THROW(waiter->AddWorkstation({WorkstationId(), "waiting", "", TimePoint{}}));
}

}  // namespace
}  // namespace waymark::store
