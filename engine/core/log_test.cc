// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/log.h"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace waymark {
namespace {

class LogTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sink_ = std::make_shared<MemorySink>();
    Logger::Instance().AddSink(sink_);
    Logger::Instance().SetMinimumLevel(LogLevel::kInfo);
  }
  void TearDown() override { Logger::Instance().RemoveSink(sink_); }
  std::shared_ptr<MemorySink> sink_;
};

TEST_F(LogTest, RecordsReachTheSinkWithLevelAndModule) {
  LogWarning("calibration", "only 4 views");
  const auto records = sink_->Records();
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].level, LogLevel::kWarning);
  EXPECT_EQ(records[0].module, "calibration");
  EXPECT_EQ(records[0].message, "only 4 views");
}

TEST_F(LogTest, BelowMinimumLevelIsDropped) {
  LogDebug("sim", "noisy detail");
  EXPECT_TRUE(sink_->Records().empty());
  Logger::Instance().SetMinimumLevel(LogLevel::kDebug);
  LogDebug("sim", "now visible");
  EXPECT_EQ(sink_->Records().size(), 1u);
}

TEST_F(LogTest, RemovedSinkReceivesNothing) {
  Logger::Instance().RemoveSink(sink_);
  LogError("robot", "link down");
  EXPECT_TRUE(sink_->Records().empty());
}

TEST_F(LogTest, ConcurrentWritersLoseNoRecord) {
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([] {
      for (int i = 0; i < 250; ++i) LogInfo("thread", "message");
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(sink_->Records().size(), 1000u);
}

}  // namespace
}  // namespace waymark
