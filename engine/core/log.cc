// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/log.h"

#include <algorithm>
#include <cstdio>

namespace waymark {

std::string_view ToString(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug:
      return "DEBUG";
    case LogLevel::kInfo:
      return "INFO";
    case LogLevel::kWarning:
      return "WARNING";
    case LogLevel::kError:
      return "ERROR";
  }
  return "?";
}

void StderrSink::Write(const LogRecord& record) {
  const std::string_view level = ToString(record.level);
  std::fprintf(stderr, "%.*s [%s] %s\n", static_cast<int>(level.size()), level.data(),
               record.module.c_str(), record.message.c_str());
}

void MemorySink::Write(const LogRecord& record) {
  std::lock_guard lock(mutex_);
  records_.push_back(record);
}

std::vector<LogRecord> MemorySink::Records() const {
  std::lock_guard lock(mutex_);
  return records_;
}

void MemorySink::Clear() {
  std::lock_guard lock(mutex_);
  records_.clear();
}

Logger& Logger::Instance() {
  static Logger logger;
  return logger;
}

void Logger::AddSink(std::shared_ptr<LogSink> sink) {
  if (!sink) return;
  std::lock_guard lock(mutex_);
  sinks_.push_back(std::move(sink));
}

void Logger::RemoveSink(const std::shared_ptr<LogSink>& sink) {
  std::lock_guard lock(mutex_);
  sinks_.erase(std::remove(sinks_.begin(), sinks_.end(), sink), sinks_.end());
}

void Logger::SetMinimumLevel(LogLevel level) {
  std::lock_guard lock(mutex_);
  minimum_ = level;
}

LogLevel Logger::MinimumLevel() const {
  std::lock_guard lock(mutex_);
  return minimum_;
}

void Logger::Log(LogLevel level, std::string_view module, std::string_view message) {
  std::lock_guard lock(mutex_);
  if (level < minimum_ || sinks_.empty()) return;
  const LogRecord record{level, std::string(module), std::string(message),
                         std::chrono::system_clock::now()};
  for (const auto& sink : sinks_) sink->Write(record);
}

}  // namespace waymark
