// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/camera_view/stereo_camera_view.h"

#include <QHBoxLayout>
#include <QLabel>
#include <QVBoxLayout>

#include "widgets/camera_view/image_view.h"

namespace waymark::widgets {
namespace {

constexpr auto kFpsWindow = std::chrono::seconds(1);

QWidget* Titled(const QString& title, QWidget* content, QWidget* parent) {
  auto* box = new QWidget(parent);
  auto* layout = new QVBoxLayout(box);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(2);
  auto* label = new QLabel(title, box);
  label->setAlignment(Qt::AlignHCenter);
  layout->addWidget(label);
  layout->addWidget(content, 1);
  return box;
}

}  // namespace

StereoCameraView::StereoCameraView(QWidget* parent) : QWidget(parent) {
  left_ = new ImageView(this);
  left_->setObjectName(QStringLiteral("leftImageView"));
  right_ = new ImageView(this);
  right_->setObjectName(QStringLiteral("rightImageView"));
  status_ = new QLabel(this);
  status_->setObjectName(QStringLiteral("cameraStatus"));
  status_->setTextInteractionFlags(Qt::TextSelectableByMouse);

  auto* images = new QHBoxLayout;
  images->setSpacing(6);
  images->addWidget(Titled(tr("Left camera"), left_, this), 1);
  images->addWidget(Titled(tr("Right camera"), right_, this), 1);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addLayout(images, 1);
  layout->addWidget(status_);

  connect(left_, &ImageView::cursorMoved, this,
          [this](QPointF p, int grey) { onCursor(Side::kLeft, p, grey); });
  connect(right_, &ImageView::cursorMoved, this,
          [this](QPointF p, int grey) { onCursor(Side::kRight, p, grey); });
  for (ImageView* view : {left_, right_}) {
    connect(view, &ImageView::cursorLeft, this, [this] {
      cursor_text_.clear();
      updateStatus();
    });
  }
  updateStatus();
}

StereoCameraView::~StereoCameraView() { setSource(nullptr); }

void StereoCameraView::setSource(LiveFrameSource* source) {
  if (source_ == source) return;
  if (source_ != nullptr) {
    disconnect(source_, nullptr, this, nullptr);
    if (holding_source_) source_->release();
  }
  holding_source_ = false;
  source_ = source;
  if (source_ == nullptr) return;
  connect(source_, &LiveFrameSource::frameReady, this, &StereoCameraView::onFrame);
  connect(source_, &LiveFrameSource::grabFailed, this, [this](const QString& message) {
    error_text_ = message;
    updateStatus();
  });
  if (isVisible()) {
    updateDisplaySize();
    source_->acquire();
    holding_source_ = true;
  }
}

ImageView* StereoCameraView::imageView(Side side) const {
  return side == Side::kLeft ? left_ : right_;
}

void StereoCameraView::setOverlay(Side side, ImageOverlay overlay) {
  imageView(side)->setOverlay(std::move(overlay));
}

double StereoCameraView::displayedFps() const {
  if (present_times_.size() < 2) return 0.0;
  const double seconds =
      std::chrono::duration<double>(present_times_.back() - present_times_.front()).count();
  return seconds > 0.0 ? (present_times_.size() - 1) / seconds : 0.0;
}

QString StereoCameraView::statusText() const { return status_->text(); }

void StereoCameraView::showEvent(QShowEvent* event) {
  QWidget::showEvent(event);
  if (source_ != nullptr && !holding_source_) {
    updateDisplaySize();
    source_->acquire();
    holding_source_ = true;
  }
}

void StereoCameraView::hideEvent(QHideEvent* event) {
  QWidget::hideEvent(event);
  if (source_ != nullptr && holding_source_) {
    source_->release();
    holding_source_ = false;
  }
}

void StereoCameraView::resizeEvent(QResizeEvent* event) {
  QWidget::resizeEvent(event);
  updateDisplaySize();
}

void StereoCameraView::updateDisplaySize() {
  if (source_ == nullptr) return;
  const double dpr = devicePixelRatioF();
  source_->setDisplaySize(
      QSize(static_cast<int>(left_->width() * dpr), static_cast<int>(left_->height() * dpr)));
}

void StereoCameraView::onFrame(const DisplayFramePair& frame) {
  if (frame.raw == nullptr) return;
  // Aliasing pointers: each side keeps the whole pair alive.
  left_->setImage(frame.left, frame.covered_px,
                  std::shared_ptr<const Image8>(frame.raw, &frame.raw->left));
  right_->setImage(frame.right, frame.covered_px,
                   std::shared_ptr<const Image8>(frame.raw, &frame.raw->right));
  image_size_ = QSize(frame.raw->left.width, frame.raw->left.height);
  const auto now = std::chrono::steady_clock::now();
  present_times_.push_back(now);
  while (present_times_.size() > 2 && now - present_times_.front() > kFpsWindow) {
    present_times_.pop_front();
  }
  ++frames_shown_;
  last_pair_id_ = frame.pair_id;
  error_text_.clear();
  updateStatus();
  emit framePresented(frame.pair_id);
}

void StereoCameraView::onCursor(Side side, QPointF image_px, int grey_value) {
  const QString which = side == Side::kLeft ? tr("left") : tr("right");
  if (grey_value < 0) {
    cursor_text_.clear();
  } else {
    cursor_text_ = tr("%1 (%2, %3) grey %4")
                       .arg(which)
                       .arg(image_px.x(), 0, 'f', 1)
                       .arg(image_px.y(), 0, 'f', 1)
                       .arg(grey_value);
  }
  updateStatus();
}

void StereoCameraView::updateStatus() {
  QStringList parts;
  if (image_size_.isEmpty()) {
    parts << tr("No images yet");
  } else {
    parts << tr("%1 × %2 px").arg(image_size_.width()).arg(image_size_.height());
    parts << tr("%1 fps").arg(displayedFps(), 0, 'f', 1);
    parts << tr("pair %1").arg(last_pair_id_);
  }
  if (!cursor_text_.isEmpty()) parts << cursor_text_;
  if (!error_text_.isEmpty()) parts << tr("camera error: %1").arg(error_text_);
  status_->setText(parts.join(QStringLiteral(" · ")));
}

}  // namespace waymark::widgets
