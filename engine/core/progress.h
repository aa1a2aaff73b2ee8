// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Progress reporting and cancellation for all long engine work (calibration solves, map building,
// jobs). Work takes a `const CancellationToken&` and a `ProgressSink&`, reports fractions in
// [0, 1] with a short stage name, and checks the token between steps. Cancelled work throws
// waymark::Cancelled (or returns a cancelled status) and leaves no partial result.

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

namespace waymark {

// Shared flag: copies observe the same state, so the GUI keeps one copy and hands another to
// the worker thread.
class CancellationToken {
 public:
  CancellationToken();

  void Cancel() const;
  bool IsCancelled() const;
  // Throws waymark::Cancelled when Cancel() was called on any copy.
  void ThrowIfCancelled() const;

 private:
  std::shared_ptr<std::atomic<bool>> flag_;
};

// Receives progress. Implementations must be cheap and thread-safe (the GUI's posts a queued
// signal); fraction is in [0, 1], stage is plain English ("solving", "view 3 of 20").
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void Report(double fraction, std::string_view stage) = 0;
};

// Discards progress; the default when nobody is watching.
class NullProgress final : public ProgressSink {
 public:
  void Report(double, std::string_view) override {}
  static NullProgress& Instance();
};

// Maps [0, 1] of a sub-task onto [begin, end] of a parent sink, so nested work reports one
// monotonic overall fraction. Fractions are clamped; reports that would go backwards are raised
// to the last reported value.
class SubProgress final : public ProgressSink {
 public:
  SubProgress(ProgressSink& parent, double begin, double end);
  void Report(double fraction, std::string_view stage) override;

 private:
  ProgressSink& parent_;
  double begin_;
  double end_;
  double last_ = 0.0;
};

// Remembers the last report; for tests and command-line progress lines.
class RecordingProgress final : public ProgressSink {
 public:
  void Report(double fraction, std::string_view stage) override;
  double last_fraction() const { return last_fraction_.load(); }
  int report_count() const { return count_.load(); }
  std::string last_stage() const;

 private:
  std::atomic<double> last_fraction_{0.0};
  std::atomic<int> count_{0};
  mutable std::mutex mutex_;
  std::string last_stage_;
};

}  // namespace waymark
