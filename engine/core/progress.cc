// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/core/progress.h"

#include <algorithm>

#include "engine/core/errors.h"

namespace waymark {

CancellationToken::CancellationToken() : flag_(std::make_shared<std::atomic<bool>>(false)) {}

void CancellationToken::Cancel() const { flag_->store(true, std::memory_order_release); }

bool CancellationToken::IsCancelled() const { return flag_->load(std::memory_order_acquire); }

void CancellationToken::ThrowIfCancelled() const {
  if (IsCancelled()) throw Cancelled();
}

NullProgress& NullProgress::Instance() {
  static NullProgress instance;
  return instance;
}

SubProgress::SubProgress(ProgressSink& parent, double begin, double end)
    : parent_(parent), begin_(begin), end_(end) {
  Require(begin >= 0.0 && end <= 1.0 && begin <= end, "SubProgress needs 0 <= begin <= end <= 1");
}

void SubProgress::Report(double fraction, std::string_view stage) {
  const double clamped = std::clamp(fraction, 0.0, 1.0);
  last_ = std::max(last_, clamped);
  parent_.Report(begin_ + (end_ - begin_) * last_, stage);
}

void RecordingProgress::Report(double fraction, std::string_view stage) {
  {
    std::lock_guard lock(mutex_);
    last_stage_ = std::string(stage);
  }
  last_fraction_.store(fraction);
  count_.fetch_add(1);
}

std::string RecordingProgress::last_stage() const {
  std::lock_guard lock(mutex_);
  return last_stage_;
}

}  // namespace waymark
