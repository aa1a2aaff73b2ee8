// SPDX-License-Identifier: GPL-3.0-or-later
// A reader (the GUI) lists maps and jobs while writers (jobs) append steps, each through its
// own connection: with WAL and the busy timeout nobody sees "database is locked".
#include <gtest/gtest.h>

#include <atomic>
#include <random>
#include <thread>

#include "engine/store/sqlite_store.h"
#include "engine/store/store_test_util.h"

namespace waymark::store {
namespace {

TEST(StoreConcurrency, ReaderListsWhileWritersAppendJobSteps) {
  testing::TempDir dir;
  const auto file = dir / "w.db";
  WorkstationId station;
  {
    auto setup_store = OpenSqliteStore(file);
    std::mt19937_64 rng(1);
    const auto setup = testing::AddSampleSetup(*setup_store, 4, "station");
    station = setup.workstation;
    for (int i = 0; i < 5; ++i) setup_store->SaveMap(testing::MakeSampleMap(setup, rng, 4, 30));
  }
  constexpr int kWriters = 2;
  constexpr int kStepsPerWriter = 150;
  std::atomic<int> writers_done{0};
  std::atomic<int> failures{0};
  std::atomic<int> reads{0};
  std::string first_failure;
  std::mutex failure_mutex;
  auto record_failure = [&](const std::exception& error) {
    std::lock_guard lock(failure_mutex);
    if (failures++ == 0) first_failure = error.what();
  };

  std::vector<std::thread> threads;
  std::vector<JobId> jobs(kWriters);
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      try {
        auto store = OpenSqliteStore(file);
        std::mt19937_64 rng(100 + w);
        JobRecord job;
        job.workstation = station;
        job.kind = "pick";
        jobs[w] = store->StartJob(job);
        for (int i = 0; i < kStepsPerWriter; ++i) {
          JobStepRecord step;
          step.step_index = i;
          step.base_from_object_detected = testing::RandomPose(rng);
          step.base_from_flange_commanded = testing::RandomPose(rng);
          store->AppendJobStep(jobs[w], step);
        }
        store->FinishJob(jobs[w], JobStatus::kSucceeded, "done");
      } catch (const std::exception& error) {
        record_failure(error);
      }
      ++writers_done;
    });
  }
  threads.emplace_back([&] {
    try {
      auto store = OpenSqliteStore(file);
      while (writers_done.load() < kWriters) {
        const auto maps = store->MapsOf(station);
        if (maps.size() != 5u)
          throw std::runtime_error("reader saw " + std::to_string(maps.size()) + " maps");
        for (const auto& job : store->Jobs({})) {
          const auto steps = store->JobSteps(job.id);
          // Steps are appended in order, one transaction each: a prefix is always visible.
          for (std::size_t i = 0; i < steps.size(); ++i) {
            if (steps[i].step_index != static_cast<int>(i))
              throw std::runtime_error("gap in steps");
          }
        }
        ++reads;
      }
    } catch (const std::exception& error) {
      record_failure(error);
    }
  });
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0) << first_failure;
  EXPECT_GT(reads.load(), 0);
  auto store = OpenSqliteStore(file);
  for (const JobId job : jobs) {
    EXPECT_EQ(store->JobSteps(job).size(), static_cast<std::size_t>(kStepsPerWriter));
    EXPECT_EQ(store->Job(job)->status, JobStatus::kSucceeded);
  }
}

TEST(StoreConcurrency, OneStoreObjectIsSafeToShareBetweenThreads) {
  testing::TempDir dir;
  auto store = OpenSqliteStore(dir / "w.db");
  const auto station = store->AddWorkstation({WorkstationId(), "s", "", TimePoint{}});
  JobRecord record;
  record.workstation = station;
  record.kind = "place";
  const JobId job = store->StartJob(record);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] {
      try {
        for (int i = 0; i < 50; ++i) {
          JobStepRecord step;
          step.step_index = t * 1000 + i;
          store->AppendJobStep(job, step);
          store->Jobs({});
        }
      } catch (const std::exception&) {
        ++failures;
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(store->JobSteps(job).size(), 150u);
}

}  // namespace
}  // namespace waymark::store
