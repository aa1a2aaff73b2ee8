// SPDX-License-Identifier: GPL-3.0-or-later
// Crash safety: a child process writes maps (with observations and images), deletes old ones
// and collects image garbage in a loop, and is killed with SIGKILL at a random moment, 200
// times. After each kill the database must open, pass integrity_check and foreign_key_check,
// show every map the child reported as committed, show every visible map complete, and every
// image a map refers to must be on disk and intact.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <random>
#include <set>
#include <thread>

#include "engine/store/sqlite_store.h"
#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

constexpr int kKills = 200;
constexpr int kMarkers = 3;

// Child -> parent reports, 9 bytes each: 'S' map committed, 'D' map about to be deleted,
// 'E' the child failed (then the id is meaningless and the child exits).
void Report(int fd, char tag, std::int64_t id) {
  char buffer[9];
  buffer[0] = tag;
  std::memcpy(buffer + 1, &id, sizeof id);
  [[maybe_unused]] const ssize_t n = ::write(fd, buffer, sizeof buffer);
}

// "crash <seed>-<k> obs=<n>": the name says how many observations a complete map has.
int ExpectedObservations(const std::string& name) {
  const auto at = name.find("obs=");
  return at == std::string::npos ? -1 : std::stoi(name.substr(at + 4));
}

[[noreturn]] void WriterLoop(const std::filesystem::path& file, WorkstationId station,
                             const std::vector<MarkerId>& markers, CadModelId model, int fd,
                             std::uint64_t seed) {
  try {
    auto store = OpenSqliteStore(file);
    std::mt19937_64 rng(seed);
    testing::SampleSetup setup{station, model, markers, {100, 101, 102}};
    for (int k = 0;; ++k) {
      std::vector<ImageHash> images;
      for (int v = 0; v < 2; ++v)
        images.push_back(store->PutImage(testing::RandomBytes(rng, 2048)));
      const int observations = 4 + static_cast<int>(rng() % 13);
      MapRecord map = testing::MakeSampleMap(setup, rng, 2, observations, images);
      map.name = "crash " + std::to_string(seed) + "-" + std::to_string(k) +
                 " obs=" + std::to_string(observations);
      Report(fd, 'S', store->SaveMap(map).value());
      // Keep the database small: delete the oldest map once there are more than 12.
      const auto maps = store->MapsOf(station);
      if (maps.size() > 12) {
        Report(fd, 'D', maps.back().id.value());
        store->DeleteMap(maps.back().id);
      }
      if (k % 5 == 4) store->CollectImageGarbage(std::chrono::seconds(0));
    }
  } catch (const std::exception& error) {
    Report(fd, 'E', 0);
    [[maybe_unused]] const ssize_t n = ::write(fd, error.what(), std::strlen(error.what()));
  }
  ::_exit(3);
}

TEST(StoreCrash, SigkillAtRandomMomentsLosesNothingCommitted) {
  testing::TempDir dir;
  const auto file = dir / "crash.db";
  WorkstationId station;
  CadModelId model;
  std::vector<MarkerId> markers;
  {
    auto store = OpenSqliteStore(file);
    const auto setup = testing::AddSampleSetup(*store, kMarkers, "crash station");
    station = setup.workstation;
    model = setup.model;
    markers = setup.markers;
  }  // no connection may be open across fork()

  // Calibrate the kill window to this machine and build (fsync latency, sanitizers): time a
  // writer to its first commit (t_first) and per further map (t_map), then kill uniformly in
  // [0, t_first + 4 t_map], so kills land in start-up, image writes, map writes and deletes.
  double t_first_ms = 0.0;
  double t_map_ms = 0.0;
  {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const auto forked = std::chrono::steady_clock::now();
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      WriterLoop(file, station, markers, model, fds[1], 999);
    }
    ::close(fds[1]);
    std::vector<std::chrono::steady_clock::time_point> commits;
    char record[9];
    while (commits.size() < 4 && ::read(fds[0], record, sizeof record) == 9) {
      if (record[0] == 'E') break;
      if (record[0] == 'S') commits.push_back(std::chrono::steady_clock::now());
    }
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
    ::close(fds[0]);
    ASSERT_EQ(commits.size(), 4u) << "the calibration writer failed";
    t_first_ms = std::chrono::duration<double, std::milli>(commits[0] - forked).count();
    t_map_ms = std::chrono::duration<double, std::milli>(commits[3] - commits[0]).count() / 3.0;
  }
  const int max_delay_us = static_cast<int>(1000.0 * (t_first_ms + 4.0 * t_map_ms));
  std::printf("writer: first commit after %.1f ms, then %.1f ms per map; kill window 0-%.1f ms\n",
              t_first_ms, t_map_ms, max_delay_us / 1000.0);

  std::mt19937_64 rng(20261213);
  std::uniform_int_distribution<int> delay_us(0, max_delay_us);
  std::set<std::int64_t> must_exist;
  int kills_before_first_commit = 0;
  int total_commits = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int kill_index = 0; kill_index < kKills; ++kill_index) {
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(fds[0]);
      WriterLoop(file, station, markers, model, fds[1], 1000 + kill_index);
    }
    ::close(fds[1]);
    // Even kills: at a random moment after the fork (open, image writes, the first maps). Odd
    // kills: at a random moment after the child's first commit, so that half of the kills land
    // in the middle of map writes however slow the machine is at the moment.
    std::string reports;
    if (kill_index % 2 == 1) {
      char record[9];
      while (::read(fds[0], record, sizeof record) == 9) {
        reports.append(record, sizeof record);
        if (record[0] != 'S' && record[0] != 'D') break;  // 'E': the writer failed
        if (record[0] == 'S') break;
      }
      std::this_thread::sleep_for(
          std::chrono::microseconds(delay_us(rng) % static_cast<int>(1000.0 * 4.0 * t_map_ms + 1)));
    } else {
      std::this_thread::sleep_for(std::chrono::microseconds(delay_us(rng)));
    }
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);

    char buffer[4096];
    for (ssize_t n; (n = ::read(fds[0], buffer, sizeof buffer)) > 0;) reports.append(buffer, n);
    ::close(fds[0]);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "the writer ended by itself at kill " << kill_index << ": "
        << (reports.size() > 9 ? reports.substr(9) : reports);
    int commits = 0;
    for (std::size_t at = 0; at + 9 <= reports.size(); at += 9) {
      std::int64_t id = 0;
      std::memcpy(&id, reports.data() + at + 1, sizeof id);
      if (reports[at] == 'S') {
        must_exist.insert(id);
        ++commits;
      } else if (reports[at] == 'D') {
        must_exist.erase(id);  // deleted or maybe deleted: no longer required
      }
    }
    total_commits += commits;
    if (commits == 0) ++kills_before_first_commit;

    // After the kill: opens (recovering the WAL), intact, complete.
    auto store = OpenSqliteStore(file);
    const CheckReport report = store->Check();
    ASSERT_TRUE(report.ok) << "after kill " << kill_index << ": " << report.Summary();
    std::set<std::int64_t> visible;
    for (const auto& summary : store->MapsOf(station)) {
      visible.insert(summary.id.value());
      const int expected = ExpectedObservations(summary.name);
      ASSERT_EQ(summary.observation_count, expected)
          << "partial map " << summary.id << " after kill " << kill_index;
      ASSERT_EQ(summary.marker_count, kMarkers) << "partial map " << summary.id;
      const auto map = store->Map(summary.id);
      ASSERT_TRUE(map);
      ASSERT_EQ(static_cast<int>(map->observations.size()), expected);
      for (const auto& observation : map->observations) {
        ASSERT_FALSE(observation.image.empty());
        ASSERT_EQ(store->ReadImage(observation.image).size(), 2048u);  // present and intact
      }
    }
    for (const std::int64_t id : must_exist) {
      ASSERT_TRUE(visible.count(id)) << "committed map " << id << " lost after kill " << kill_index;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "%d SIGKILLs in %.1f s; %d maps committed in total; %d kills came before the "
      "child's first commit (during open, image writes or the first map)\n",
      kKills, seconds, total_commits, kills_before_first_commit);
  // The kills must have interrupted real work, not only process start-up: every odd kill comes
  // after a commit (so a writer that never commits fails here), and the even ones, timed from the
  // fork, still reach past the first commit sometimes unless the machine is very slow.
  EXPECT_GE(total_commits, kKills / 2);
  EXPECT_LE(kills_before_first_commit, kKills / 2);
}

}  // namespace
}  // namespace waymark::store
