// SPDX-License-Identifier: GPL-3.0-or-later
// The store's targets (issue 7): saving a map of 10 views x 4 markers with 350 observations
// <= 50 ms, listing 10,000 jobs <= 100 ms, on a real file with WAL and synchronous=FULL; and
// (issue 14) a built map saved by workflows::SaveMapBuild with all its observations <= 50 ms.
// Baselines timed in the same run, on the same schema and the same rows, with raw SQLite:
//  - the same inserts in one transaction with synchronous=OFF (the cost without durability);
//  - a naive loop of auto-committed inserts with synchronous=FULL (one fsync per row);
//  - stepping through the 10,000 job rows without building records.
// Wall-clock time (UseRealTime): fsync waits are not CPU time. For figures, run
// `store_bench --benchmark_min_time=2`; ctest runs it briefly as a smoke test.

#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <stdlib.h>

#include <filesystem>
#include <random>

#include "engine/mapping/mapping_test_util.h"
#include "engine/store/migrations_impl.h"
#include "engine/store/sqlite_store.h"
#include "engine/workflows/map_store.h"

namespace {

using namespace waymark;
using namespace waymark::store;

struct BenchDir {
  BenchDir() {
    // A real disk, not tmpfs: the durability cost is part of what is measured.
    std::string pattern =
        (std::filesystem::temp_directory_path() / "waymark-bench-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) std::abort();
    path = pattern;
  }
  ~BenchDir() { std::filesystem::remove_all(path); }
  std::filesystem::path path;
};

Pose RandomPose(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Pose(Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix(),
              Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.1);
}

struct Setup {
  WorkstationId station;
  CadModelId model;
  std::vector<MarkerId> markers;
};

Setup AddSetup(Store& store) {
  Setup setup;
  setup.station = store.AddWorkstation({WorkstationId(), "bench", "", TimePoint{}});
  setup.model = store.AddCadModel(
      {CadModelId(), std::string(64, 'a'), "part.stl", LengthUnit::kMillimetre, "part"});
  for (int i = 0; i < 4; ++i)
    setup.markers.push_back(store.AddMarker({MarkerId(), "artm-m", i, 40}));
  return setup;
}

// 10 views x 4 markers; 350 observations: each view sees every marker in several detections
// (both cameras, candidates) plus the object, some rejected.
MapRecord BenchMap(const Setup& setup, std::mt19937_64& rng) {
  MapRecord map;
  map.workstation = setup.station;
  map.object_model = setup.model;
  map.name = "bench map";
  map.quality = {10, 10, 0.1, 0.05, 0.3, 0.1};
  for (const MarkerId marker : setup.markers) {
    map.markers.push_back({marker, RandomPose(rng), 0.2, 0.1, 80});
  }
  for (int i = 0; i < 350; ++i) {
    MapObservationRecord observation;
    observation.view_index = i % 10;
    if (i % 5 != 4) observation.marker = setup.markers[i % 4];
    observation.camera_from_target = RandomPose(rng);
    observation.accepted = i % 9 != 0;
    if (!observation.accepted) observation.rejection_reason = "disagrees with the map by 2 mm";
    map.observations.push_back(observation);
  }
  return map;
}

void BM_SaveMap_Store(benchmark::State& state) {
  BenchDir dir;
  auto store = OpenSqliteStore(dir.path / "bench.db");
  std::mt19937_64 rng(1);
  const Setup setup = AddSetup(*store);
  const MapRecord map = BenchMap(setup, rng);
  for (auto _ : state) benchmark::DoNotOptimize(store->SaveMap(map));
  state.counters["observations"] = 350;
}
BENCHMARK(BM_SaveMap_Store)->Unit(benchmark::kMillisecond)->UseRealTime();

// The issue-14 target: a built map saved with every observation through workflows::SaveMapBuild
// (the map session's save: markers and model looked up, the previous map archived, the record
// with its relations of both methods and their covariances). 10 views x 5 grabs x (the object +
// 4 FPM markers) = 250 observations, built with mapping::BuildMap on synthetic observations
// (outside the timing); no images (their bytes are the file system's cost, not the store's).
void BM_SaveMapBuild_Workflow(benchmark::State& state) {
  BenchDir dir;
  auto store = OpenSqliteStore(dir.path / "bench.db");
  mapping::testing::SyntheticScene scene({5, 6, 7, 8}, 1);
  workflows::MapBuildSessionResult result;
  result.status = workflows::MapBuildSessionStatus::kOk;
  result.input = scene.M2oInput(10, 5, mapping::testing::ObjectNoise{});
  result.build = mapping::BuildMap(result.input);
  result.evidence.resize(result.build.views.size());
  if (!result.build.IsUsable()) {
    state.SkipWithError(("the bench map was not built: " + result.build.message).c_str());
    return;
  }
  workflows::MapSaveOptions options;
  options.workstation = "bench";
  options.object_model_hash = std::string(64, 'b');
  options.object_model_file = "part.obj";
  std::size_t observations = 0;
  for (auto _ : state) {
    const workflows::SavedMap saved = workflows::SaveMapBuild(*store, result, options);
    benchmark::DoNotOptimize(saved.id);
    state.PauseTiming();
    observations = store->Map(saved.id)->observations.size();
    // A workstation has a few maps, not thousands: keep one to archive, as on a real cell.
    for (const MapId archived : saved.archived) store->DeleteMap(archived);
    state.ResumeTiming();
  }
  state.counters["observations"] = static_cast<double>(observations);
}
BENCHMARK(BM_SaveMapBuild_Workflow)->Unit(benchmark::kMillisecond)->UseRealTime();

// Raw SQLite on the same schema: `transaction` = one BEGIN/COMMIT around the map, `synchronous`
// = the PRAGMA value.
void RawSaveMap(benchmark::State& state, bool transaction, const char* synchronous) {
  BenchDir dir;
  sqlite3* db = nullptr;
  sqlite3_open((dir.path / "raw.db").c_str(), &db);
  sqlite3_exec(db, "PRAGMA journal_mode = WAL; PRAGMA foreign_keys = ON", nullptr, nullptr,
               nullptr);
  sqlite3_exec(db, (std::string("PRAGMA synchronous = ") + synchronous).c_str(), nullptr, nullptr,
               nullptr);
  sqlite::RunMigrations(db, sqlite::SchemaMigrations(), "raw.db");
  const std::string rows =
      "INSERT INTO workstations VALUES (1, 'bench', '', '2026-01-01T00:00:00.000000Z');"
      "INSERT INTO cad_models VALUES (1, '" +
      std::string(64, 'a') +
      "', 'p', 'mm', 'p');"
      "INSERT INTO markers VALUES (1, 'artm-m', 0, 40), (2, 'artm-m', 1, 40),"
      " (3, 'artm-m', 2, 40), (4, 'artm-m', 3, 40);";
  sqlite3_exec(db, rows.c_str(), nullptr, nullptr, nullptr);
  sqlite3_stmt* insert_map = nullptr;
  sqlite3_stmt* insert_marker = nullptr;
  sqlite3_stmt* insert_observation = nullptr;
  sqlite3_prepare_v2(db,
                     "INSERT INTO maps(workstation_id, kind, cad_model_id, name, created_utc, "
                     "status, view_count, accepted_view_count, rms_translation_mm, "
                     "rms_rotation_deg, max_spread_translation_mm, max_spread_rotation_deg) "
                     "VALUES (1, 'M2O', 1, 'bench', '2026-01-01T00:00:00.000000Z', 'active', "
                     "10, 10, 0.1, 0.05, 0.3, 0.1)",
                     -1, &insert_map, nullptr);
  sqlite3_prepare_v2(db,
                     "INSERT INTO map_markers(map_id, marker_id, marker_from_object, method, "
                     "spread_translation_mm, spread_rotation_deg, observation_count) "
                     "VALUES (?, ?, ?, 'view-mean', 0.2, 0.1, 80)",
                     -1, &insert_marker, nullptr);
  sqlite3_prepare_v2(db,
                     "INSERT INTO map_observations(map_id, view_index, marker_id, "
                     "camera_from_target, accepted, rejection_reason, image) "
                     "VALUES (?, ?, ?, ?, 1, '', NULL)",
                     -1, &insert_observation, nullptr);
  const std::vector<std::uint8_t> pose(96, 0);
  for (auto _ : state) {
    if (transaction) sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    sqlite3_step(insert_map);
    sqlite3_reset(insert_map);
    const sqlite3_int64 map_id = sqlite3_last_insert_rowid(db);
    for (int m = 1; m <= 4; ++m) {
      sqlite3_bind_int64(insert_marker, 1, map_id);
      sqlite3_bind_int(insert_marker, 2, m);
      sqlite3_bind_blob(insert_marker, 3, pose.data(), 96, SQLITE_STATIC);
      sqlite3_step(insert_marker);
      sqlite3_reset(insert_marker);
    }
    for (int i = 0; i < 350; ++i) {
      sqlite3_bind_int64(insert_observation, 1, map_id);
      sqlite3_bind_int(insert_observation, 2, i % 10);
      sqlite3_bind_int(insert_observation, 3, 1 + i % 4);
      sqlite3_bind_blob(insert_observation, 4, pose.data(), 96, SQLITE_STATIC);
      sqlite3_step(insert_observation);
      sqlite3_reset(insert_observation);
    }
    if (transaction) sqlite3_exec(db, "COMMIT", nullptr, nullptr, nullptr);
  }
  sqlite3_finalize(insert_map);
  sqlite3_finalize(insert_marker);
  sqlite3_finalize(insert_observation);
  sqlite3_close(db);
}

void BM_SaveMap_RawOneTransactionSyncOffBaseline(benchmark::State& state) {
  RawSaveMap(state, true, "OFF");
}
BENCHMARK(BM_SaveMap_RawOneTransactionSyncOffBaseline)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_SaveMap_RawAutocommitSyncFullBaseline(benchmark::State& state) {
  RawSaveMap(state, false, "FULL");
}
BENCHMARK(BM_SaveMap_RawAutocommitSyncFullBaseline)->Unit(benchmark::kMillisecond)->UseRealTime();

struct JobsDatabase {
  JobsDatabase() {
    store = OpenSqliteStore(dir.path / "jobs.db");
    const auto station = store->AddWorkstation({WorkstationId(), "bench", "", TimePoint{}});
    store->Atomically([&] {
      for (int i = 0; i < 10000; ++i) {
        JobRecord job;
        job.workstation = station;
        job.kind = i % 2 ? "pick" : "place";
        job.started = TimePoint(std::chrono::seconds(1'700'000'000 + 60 * i));
        job.status = JobStatus::kSucceeded;
        job.finished = job.started + std::chrono::seconds(40);
        job.message = "placed within 0.3 mm";
        store->StartJob(job);
      }
    });
  }
  BenchDir dir;
  std::unique_ptr<Store> store;
};

void BM_ListJobs_Store(benchmark::State& state) {
  JobsDatabase database;
  for (auto _ : state) {
    const auto jobs = database.store->Jobs({});
    if (jobs.size() != 10000u) state.SkipWithError("expected 10000 jobs");
    benchmark::DoNotOptimize(jobs.data());
  }
}
BENCHMARK(BM_ListJobs_Store)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ListJobs_RawStepBaseline(benchmark::State& state) {
  JobsDatabase database;
  database.store.reset();
  sqlite3* db = nullptr;
  sqlite3_open((database.dir.path / "jobs.db").c_str(), &db);
  sqlite3_stmt* select = nullptr;
  sqlite3_prepare_v2(db,
                     "SELECT id, workstation_id, map_id, robot_id, kind, started_utc, "
                     "finished_utc, status, message FROM jobs ORDER BY started_utc DESC, id DESC",
                     -1, &select, nullptr);
  for (auto _ : state) {
    int rows = 0;
    while (sqlite3_step(select) == SQLITE_ROW) {
      benchmark::DoNotOptimize(sqlite3_column_text(select, 5));
      ++rows;
    }
    sqlite3_reset(select);
    if (rows != 10000) state.SkipWithError("expected 10000 rows");
  }
  sqlite3_finalize(select);
  sqlite3_close(db);
}
BENCHMARK(BM_ListJobs_RawStepBaseline)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
