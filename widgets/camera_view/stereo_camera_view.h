// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// StereoCameraView: the live stereo pair side by side (left = camera frame CCS, right), fed by a
// LiveFrameSource, with a status line: image size, displayed frame rate, frame number and the
// pixel coordinates and grey value under the cursor. Each side has its own ImageOverlay. The
// view holds the source (streams) only while it is visible.

#include <QPointer>
#include <QWidget>
#include <chrono>
#include <cstdint>
#include <deque>

#include "widgets/camera_view/image_overlay.h"
#include "widgets/camera_view/live_frame_source.h"

class QLabel;

namespace waymark::widgets {

class ImageView;

class StereoCameraView : public QWidget {
  Q_OBJECT

 public:
  enum class Side { kLeft, kRight };

  explicit StereoCameraView(QWidget* parent = nullptr);
  ~StereoCameraView() override;

  // The source is not owned; nullptr detaches.
  void setSource(LiveFrameSource* source);
  ImageView* imageView(Side side) const;
  void setOverlay(Side side, ImageOverlay overlay);

  // Frames shown per second over the last second; 0 before two frames were shown.
  double displayedFps() const;
  std::uint64_t framesShown() const { return frames_shown_; }
  std::uint64_t lastPairId() const { return last_pair_id_; }
  QString statusText() const;

 signals:
  void framePresented(std::uint64_t pair_id);

 protected:
  void showEvent(QShowEvent* event) override;
  void hideEvent(QHideEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;

 private:
  void onFrame(const DisplayFramePair& frame);
  void onCursor(Side side, QPointF image_px, int grey_value);
  void updateStatus();
  void updateDisplaySize();

  QPointer<LiveFrameSource> source_;
  bool holding_source_ = false;
  ImageView* left_ = nullptr;
  ImageView* right_ = nullptr;
  QLabel* status_ = nullptr;
  QString cursor_text_;
  QString error_text_;
  std::deque<std::chrono::steady_clock::time_point> present_times_;
  std::uint64_t frames_shown_ = 0;
  std::uint64_t last_pair_id_ = 0;
  QSize image_size_;
};

}  // namespace waymark::widgets
