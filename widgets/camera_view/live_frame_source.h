// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// LiveFrameSource: streams a CameraPair to the GUI without ever blocking the GUI thread. A grab
// thread calls CameraPair::Grab() in a loop; a display thread turns the newest pair into
// display-scaled QImages; the GUI thread receives at most one pending frame at a time through a
// queued call (newer frames replace older ones that were not shown yet, and are counted as
// dropped). Views acquire() the source while they are visible; it streams while anyone holds it.

#include <QImage>
#include <QMetaType>
#include <QObject>
#include <QSize>
#include <QString>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

#include "engine/camera/camera_pair.h"

namespace waymark::widgets {

// One pair ready for display: the raw images (for grey values and zoomed-in painting) and their
// display-scaled versions (PrepareForDisplay), which show the raw pixels [0, covered_px).
struct DisplayFramePair {
  std::shared_ptr<const FramePair> raw;
  QImage left;
  QImage right;
  QSize covered_px;
  std::uint64_t pair_id = 0;
  double grab_ms = 0.0;   // time CameraPair::Grab() took
  double scale_ms = 0.0;  // time the display scaling of both images took
};

class LiveFrameSource : public QObject {
  Q_OBJECT

 public:
  struct Counters {
    std::uint64_t grabbed = 0;    // pairs grabbed from the camera pair
    std::uint64_t scaled = 0;     // pairs display-scaled
    std::uint64_t delivered = 0;  // pairs handed to the GUI thread
    std::uint64_t dropped = 0;    // pairs replaced by a newer one before reaching the GUI
    std::uint64_t errors = 0;     // failed grabs
  };

  explicit LiveFrameSource(std::shared_ptr<CameraPair> camera_pair, QObject* parent = nullptr);
  ~LiveFrameSource() override;

  // Reference-counted streaming: the first acquire() opens the pair if needed and starts the
  // threads, the last release() stops them.
  void acquire();
  void release();
  bool isStreaming() const;

  // Largest display size of one image (the views' size); thread-safe.
  void setDisplaySize(const QSize& size);
  QSize displaySize() const;

  CameraPair& cameraPair() const { return *camera_pair_; }
  Counters counters() const;

 signals:
  void frameReady(const waymark::widgets::DisplayFramePair& frame);
  void grabFailed(const QString& message);

 private:
  void start();
  void stop();
  void grabLoop();
  void scaleLoop();
  void deliver();  // GUI thread

  std::shared_ptr<CameraPair> camera_pair_;
  int holders_ = 0;  // GUI thread only

  std::thread grab_thread_;
  std::thread scale_thread_;
  std::atomic<bool> running_{false};

  mutable std::mutex mutex_;
  std::condition_variable grabbed_cv_;
  std::shared_ptr<FramePair> grabbed_;  // newest grabbed pair not yet scaled
  double grabbed_ms_ = 0.0;
  std::unique_ptr<DisplayFramePair> ready_;  // newest scaled pair not yet delivered
  bool delivery_queued_ = false;
  QSize display_size_{960, 768};
  Counters counters_;
};

}  // namespace waymark::widgets

Q_DECLARE_METATYPE(waymark::widgets::DisplayFramePair)
