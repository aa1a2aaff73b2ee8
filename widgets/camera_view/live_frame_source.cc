// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/camera_view/live_frame_source.h"

#include <chrono>
#include <exception>

#include "engine/core/errors.h"
#include "engine/core/log.h"
#include "widgets/camera_view/display_image.h"

namespace waymark::widgets {
namespace {

double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

}  // namespace

LiveFrameSource::LiveFrameSource(std::shared_ptr<CameraPair> camera_pair, QObject* parent)
    : QObject(parent), camera_pair_(std::move(camera_pair)) {
  Require(camera_pair_ != nullptr, "LiveFrameSource: camera_pair must not be null");
  qRegisterMetaType<waymark::widgets::DisplayFramePair>();
}

LiveFrameSource::~LiveFrameSource() { stop(); }

void LiveFrameSource::acquire() {
  if (holders_++ == 0) start();
}

void LiveFrameSource::release() {
  if (holders_ == 0) return;
  if (--holders_ == 0) stop();
}

bool LiveFrameSource::isStreaming() const { return running_.load(); }

void LiveFrameSource::setDisplaySize(const QSize& size) {
  std::lock_guard lock(mutex_);
  display_size_ = size;
}

QSize LiveFrameSource::displaySize() const {
  std::lock_guard lock(mutex_);
  return display_size_;
}

LiveFrameSource::Counters LiveFrameSource::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

void LiveFrameSource::start() {
  if (running_.load()) return;
  try {
    if (camera_pair_->Status().state != CameraPairState::kOpen) camera_pair_->Open();
  } catch (const std::exception& error) {
    emit grabFailed(QString::fromLocal8Bit(error.what()));
    return;
  }
  running_.store(true);
  grab_thread_ = std::thread([this] { grabLoop(); });
  scale_thread_ = std::thread([this] { scaleLoop(); });
}

void LiveFrameSource::stop() {
  if (!running_.exchange(false)) return;
  grabbed_cv_.notify_all();
  if (grab_thread_.joinable()) grab_thread_.join();
  if (scale_thread_.joinable()) scale_thread_.join();
  std::lock_guard lock(mutex_);
  grabbed_.reset();
}

void LiveFrameSource::grabLoop() {
  while (running_.load()) {
    const auto start = std::chrono::steady_clock::now();
    try {
      auto pair = std::make_shared<FramePair>(camera_pair_->Grab());
      const double grab_ms = MsSince(start);
      std::lock_guard lock(mutex_);
      if (grabbed_ != nullptr) ++counters_.dropped;
      grabbed_ = std::move(pair);
      grabbed_ms_ = grab_ms;
      ++counters_.grabbed;
    } catch (const std::exception& error) {
      {
        std::lock_guard lock(mutex_);
        ++counters_.errors;
      }
      const QString message = QString::fromLocal8Bit(error.what());
      LogWarning("widgets", std::string("camera grab failed: ") + error.what());
      QMetaObject::invokeMethod(
          this, [this, message] { emit grabFailed(message); }, Qt::QueuedConnection);
      // Do not spin on a broken device.
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    grabbed_cv_.notify_one();
  }
}

void LiveFrameSource::scaleLoop() {
  while (true) {
    std::shared_ptr<FramePair> pair;
    double grab_ms = 0.0;
    QSize size;
    {
      std::unique_lock lock(mutex_);
      grabbed_cv_.wait(lock, [this] { return !running_.load() || grabbed_ != nullptr; });
      if (!running_.load()) return;
      pair = std::move(grabbed_);
      grabbed_.reset();
      grab_ms = grabbed_ms_;
      size = display_size_;
    }
    const auto start = std::chrono::steady_clock::now();
    auto frame = std::make_unique<DisplayFramePair>();
    try {
      frame->left = PrepareForDisplay(pair->left, size, &frame->covered_px);
      frame->right = PrepareForDisplay(pair->right, size, nullptr);
    } catch (const std::exception& error) {
      LogWarning("widgets", std::string("camera frame cannot be displayed: ") + error.what());
      continue;
    }
    frame->pair_id = pair->pair_id;
    frame->grab_ms = grab_ms;
    frame->scale_ms = MsSince(start);
    frame->raw = std::move(pair);
    bool queue = false;
    {
      std::lock_guard lock(mutex_);
      ++counters_.scaled;
      if (ready_ != nullptr) ++counters_.dropped;
      ready_ = std::move(frame);
      queue = !delivery_queued_;
      delivery_queued_ = true;
    }
    if (queue)
      QMetaObject::invokeMethod(
          this, [this] { deliver(); }, Qt::QueuedConnection);
  }
}

void LiveFrameSource::deliver() {
  std::unique_ptr<DisplayFramePair> frame;
  {
    std::lock_guard lock(mutex_);
    delivery_queued_ = false;
    frame = std::move(ready_);
    if (frame != nullptr) ++counters_.delivered;
  }
  if (frame != nullptr && running_.load()) emit frameReady(*frame);
}

}  // namespace waymark::widgets
