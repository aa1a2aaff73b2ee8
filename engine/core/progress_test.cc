// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/progress.h"

#include <gtest/gtest.h>

#include <thread>

#include "engine/core/errors.h"

namespace waymark {
namespace {

TEST(Cancellation, CopiesShareTheFlag) {
  const CancellationToken gui_side;
  const CancellationToken worker_side = gui_side;
  EXPECT_FALSE(worker_side.IsCancelled());
  EXPECT_NO_THROW(worker_side.ThrowIfCancelled());
  gui_side.Cancel();
  EXPECT_TRUE(worker_side.IsCancelled());
  EXPECT_THROW(worker_side.ThrowIfCancelled(), Cancelled);
}

TEST(Cancellation, IndependentTokensDoNotInterfere) {
  const CancellationToken a;
  const CancellationToken b;
  a.Cancel();
  EXPECT_FALSE(b.IsCancelled());
}

TEST(Cancellation, WorkerStopsWhenCancelledFromAnotherThread) {
  const CancellationToken token;
  std::thread worker([&] {
    try {
      while (true) {
        token.ThrowIfCancelled();
        std::this_thread::yield();
      }
    } catch (const Cancelled&) {
    }
  });
  token.Cancel();
  worker.join();  // hangs (and times out) if the worker never sees the cancellation
  EXPECT_TRUE(token.IsCancelled());
}

TEST(Progress, SubProgressMapsOntoParentRangeMonotonically) {
  RecordingProgress overall;
  SubProgress second_half(overall, 0.5, 1.0);
  second_half.Report(0.0, "start");
  EXPECT_DOUBLE_EQ(overall.last_fraction(), 0.5);
  second_half.Report(0.5, "half");
  EXPECT_DOUBLE_EQ(overall.last_fraction(), 0.75);
  second_half.Report(0.25, "went back");  // never goes backwards
  EXPECT_DOUBLE_EQ(overall.last_fraction(), 0.75);
  second_half.Report(7.0, "clamped");
  EXPECT_DOUBLE_EQ(overall.last_fraction(), 1.0);
  EXPECT_EQ(overall.last_stage(), "clamped");
  EXPECT_EQ(overall.report_count(), 4);
}

TEST(Progress, SubProgressRejectsBadRange) {
  RecordingProgress overall;
  EXPECT_THROW(SubProgress(overall, 0.8, 0.2), std::invalid_argument);
  EXPECT_THROW(SubProgress(overall, -0.1, 0.2), std::invalid_argument);
}

}  // namespace
}  // namespace waymark
