// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Logging facade. Engine code calls LogInfo("...") and friends; where the records go is decided
// by the application, which installs sinks (stderr, a file, the GUI's log panel, a test's memory
// sink). Thread-safe: sinks are called under one mutex, in the order they were added.

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace waymark {

enum class LogLevel { kDebug, kInfo, kWarning, kError };

std::string_view ToString(LogLevel level);

struct LogRecord {
  LogLevel level = LogLevel::kInfo;
  std::string module;   // engine module or component, e.g. "calibration"
  std::string message;  // plain text, no trailing newline
  std::chrono::system_clock::time_point time;
};

// Receives log records. Implementations must not call the logger themselves.
class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void Write(const LogRecord& record) = 0;
};

// Writes "LEVEL [module] message" lines to stderr.
class StderrSink final : public LogSink {
 public:
  void Write(const LogRecord& record) override;
};

// Keeps records in memory; for tests and the GUI's recent-messages view.
class MemorySink final : public LogSink {
 public:
  void Write(const LogRecord& record) override;
  std::vector<LogRecord> Records() const;
  void Clear();

 private:
  mutable std::mutex mutex_;
  std::vector<LogRecord> records_;
};

// Process-wide sink registry. Records below the minimum level are dropped before formatting.
class Logger {
 public:
  static Logger& Instance();

  void AddSink(std::shared_ptr<LogSink> sink);
  void RemoveSink(const std::shared_ptr<LogSink>& sink);
  void SetMinimumLevel(LogLevel level);
  LogLevel MinimumLevel() const;
  void Log(LogLevel level, std::string_view module, std::string_view message);

 private:
  Logger() = default;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<LogSink>> sinks_;
  LogLevel minimum_ = LogLevel::kInfo;
};

inline void LogDebug(std::string_view module, std::string_view message) {
  Logger::Instance().Log(LogLevel::kDebug, module, message);
}
inline void LogInfo(std::string_view module, std::string_view message) {
  Logger::Instance().Log(LogLevel::kInfo, module, message);
}
inline void LogWarning(std::string_view module, std::string_view message) {
  Logger::Instance().Log(LogLevel::kWarning, module, message);
}
inline void LogError(std::string_view module, std::string_view message) {
  Logger::Instance().Log(LogLevel::kError, module, message);
}

}  // namespace waymark
