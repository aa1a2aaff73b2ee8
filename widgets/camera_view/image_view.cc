// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/camera_view/image_view.h"

#include <QElapsedTimer>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>

#include "widgets/camera_view/display_image.h"

namespace waymark::widgets {
namespace {

constexpr double kMaxZoom = 32.0;  // screen pixels per image pixel
constexpr double kWheelStep = 1.25;

}  // namespace

ImageView::ImageView(QWidget* parent) : QWidget(parent) {
  setMouseTracking(true);
  setMinimumSize(160, 128);
  setAttribute(Qt::WA_OpaquePaintEvent);
  setSizePolicy(QSizePolicy::Expanding, QSizePolicy::Expanding);
}

void ImageView::setImage(const QImage& display, const QSize& covered_px,
                         std::shared_ptr<const Image8> raw) {
  const QSize old_size = imageSize();
  display_ = display;
  covered_px_ = covered_px.isEmpty() ? display.size() : covered_px;
  raw_ = std::move(raw);
  raw_view_ = WrapImage(raw_);
  if (fitted_ || imageSize() != old_size) fitToWindow();
  update();
}

void ImageView::setOverlay(ImageOverlay overlay) {
  overlay_ = std::move(overlay);
  update();
}

QSize ImageView::imageSize() const {
  if (raw_ != nullptr) return {raw_->width, raw_->height};
  return display_.size();
}

void ImageView::setZoom(double zoom, const QPointF& anchor) {
  const QSize size = imageSize();
  if (size.isEmpty()) return;
  const double fit = std::min(width() / static_cast<double>(size.width()),
                              height() / static_cast<double>(size.height()));
  const double clamped = std::clamp(zoom, std::min(fit, 1.0) * 0.5, kMaxZoom);
  const QPointF image_point = widgetToImage(anchor);
  zoom_ = clamped;
  offset_ = anchor - (image_point + QPointF(0.5, 0.5)) * zoom_;
  fitted_ = false;
  update();
}

void ImageView::fitToWindow() {
  const QSize size = imageSize();
  fitted_ = true;
  if (size.isEmpty()) return;
  zoom_ = std::min(width() / static_cast<double>(size.width()),
                   height() / static_cast<double>(size.height()));
  // Whole pixels, so a display image made for this size is painted without resampling.
  offset_ = QPointF(std::round((width() - size.width() * zoom_) / 2.0),
                    std::round((height() - size.height() * zoom_) / 2.0));
  update();
}

QPointF ImageView::imageToWidget(const QPointF& image_px) const {
  return offset_ + (image_px + QPointF(0.5, 0.5)) * zoom_;
}

QPointF ImageView::widgetToImage(const QPointF& widget_point) const {
  return (widget_point - offset_) / zoom_ - QPointF(0.5, 0.5);
}

std::optional<int> ImageView::greyValueAt(const QPointF& image_px) const {
  if (raw_ == nullptr) return std::nullopt;
  const int x = static_cast<int>(std::floor(image_px.x() + 0.5));
  const int y = static_cast<int>(std::floor(image_px.y() + 0.5));
  if (x < 0 || y < 0 || x >= raw_->width || y >= raw_->height) return std::nullopt;
  return raw_->at(x, y);
}

void ImageView::paintEvent(QPaintEvent* /*event*/) {
  QElapsedTimer clock;
  clock.start();
  paintImage();
  ++paint_count_;
  total_paint_ms_ += clock.nsecsElapsed() / 1e6;
}

void ImageView::paintImage() {
  QPainter painter(this);
  painter.fillRect(rect(), QColor(24, 24, 28));
  const QSize size = imageSize();
  if (size.isEmpty()) {
    painter.setPen(QColor(170, 170, 170));
    painter.drawText(rect(), Qt::AlignCenter, tr("Waiting for images…"));
    return;
  }
  const QRectF image_rect(imageToWidget(QPointF(-0.5, -0.5)),
                          QSizeF(size.width() * zoom_, size.height() * zoom_));
  // Zoomed out: the worker's display image has enough resolution. Zoomed in further: paint the
  // visible part of the raw image, pixel-exact.
  const double dpr = devicePixelRatioF();
  const double display_px_per_image_px =
      covered_px_.width() > 0 ? display_.width() / static_cast<double>(covered_px_.width()) : 0.0;
  const bool use_display =
      !display_.isNull() && zoom_ * dpr <= display_px_per_image_px * (1.0 + 1e-6);
  if (use_display || raw_view_.isNull()) {
    const QRectF display_rect(image_rect.topLeft(),
                              QSizeF(covered_px_.width() * zoom_, covered_px_.height() * zoom_));
    const QSizeF device_size = display_rect.size() * dpr;
    const QPointF top_left = display_rect.topLeft();
    const bool one_to_one = dpr == 1.0 && std::abs(device_size.width() - display_.width()) < 1.0 &&
                            std::abs(device_size.height() - display_.height()) < 1.0 &&
                            top_left == QPointF(std::round(top_left.x()), std::round(top_left.y()));
    if (one_to_one) {
      // Fitted view: the worker already scaled to this size, so painting is a plain copy.
      painter.drawImage(top_left.toPoint(), display_);
    } else {
      painter.setRenderHint(QPainter::SmoothPixmapTransform, true);
      painter.drawImage(display_rect, display_);
    }
  } else {
    const QRectF visible_widget = image_rect.intersected(QRectF(rect()));
    if (!visible_widget.isEmpty()) {
      const QPointF top_left = widgetToImage(visible_widget.topLeft()) + QPointF(0.5, 0.5);
      const QPointF bottom_right = widgetToImage(visible_widget.bottomRight()) + QPointF(0.5, 0.5);
      // Whole pixels, so nearest-neighbour painting keeps pixels square and aligned.
      const QRectF source(QPointF(std::floor(top_left.x()), std::floor(top_left.y())),
                          QPointF(std::min<double>(size.width(), std::ceil(bottom_right.x())),
                                  std::min<double>(size.height(), std::ceil(bottom_right.y()))));
      const QRectF target(imageToWidget(source.topLeft() - QPointF(0.5, 0.5)),
                          QSizeF(source.width() * zoom_, source.height() * zoom_));
      painter.setRenderHint(QPainter::SmoothPixmapTransform, zoom_ < 1.0);
      painter.drawImage(target, raw_view_, source);
    }
  }
  paintOverlay(painter);
}

void ImageView::paintOverlay(QPainter& painter) const {
  if (overlay_.empty()) return;
  painter.setRenderHint(QPainter::Antialiasing, true);
  const QSize size = imageSize();
  for (const OverlayEpipolarLine& line : overlay_.epipolar_lines) {
    const std::optional<QLineF> clipped = ClipLineToImage(line, size.width(), size.height());
    if (!clipped) continue;
    QPen pen(line.color, line.width_px);
    pen.setCosmetic(true);
    pen.setStyle(Qt::DashLine);
    painter.setPen(pen);
    painter.drawLine(QLineF(imageToWidget(clipped->p1()), imageToWidget(clipped->p2())));
  }
  for (const OverlayPolyline& polyline : overlay_.polylines) {
    if (polyline.pixels.size() < 2) continue;
    QPainterPath path(imageToWidget(polyline.pixels.front()));
    for (std::size_t i = 1; i < polyline.pixels.size(); ++i) {
      path.lineTo(imageToWidget(polyline.pixels[i]));
    }
    if (polyline.closed) path.closeSubpath();
    QPen pen(polyline.color, polyline.width_px);
    pen.setCosmetic(true);
    painter.setPen(pen);
    painter.setBrush(Qt::NoBrush);
    painter.drawPath(path);
  }
  for (const OverlayPoint& point : overlay_.points) {
    painter.setPen(Qt::NoPen);
    painter.setBrush(point.color);
    painter.drawEllipse(imageToWidget(point.pixel), point.radius_px, point.radius_px);
  }
  painter.setBrush(Qt::NoBrush);
  for (const OverlayCross& cross : overlay_.crosses) {
    const QPointF c = imageToWidget(cross.pixel);
    const double h = cross.half_size_px;
    QPen pen(cross.color, 2.0);
    pen.setCosmetic(true);
    painter.setPen(pen);
    painter.drawLine(QLineF(c.x() - h, c.y(), c.x() + h, c.y()));
    painter.drawLine(QLineF(c.x(), c.y() - h, c.x(), c.y() + h));
    if (cross.id >= 0) painter.drawText(c + QPointF(h + 2.0, -h - 2.0), QString::number(cross.id));
  }
  for (const OverlayText& text : overlay_.texts) {
    painter.setPen(text.color);
    painter.drawText(imageToWidget(text.pixel), text.text);
  }
}

void ImageView::resizeEvent(QResizeEvent* /*event*/) {
  if (fitted_) fitToWindow();
}

void ImageView::wheelEvent(QWheelEvent* event) {
  const int delta = event->angleDelta().y();
  if (delta == 0) return;
  const double steps = delta / 120.0;
  setZoom(zoom_ * std::pow(kWheelStep, steps), event->position());
  event->accept();
}

void ImageView::mousePressEvent(QMouseEvent* event) {
  if (event->button() == Qt::LeftButton || event->button() == Qt::MiddleButton) {
    panning_ = true;
    pan_last_ = event->position();
    setCursor(Qt::ClosedHandCursor);
  }
}

void ImageView::mouseMoveEvent(QMouseEvent* event) {
  if (panning_) {
    offset_ += event->position() - pan_last_;
    pan_last_ = event->position();
    fitted_ = false;
    update();
  }
  const QPointF image_px = widgetToImage(event->position());
  emit cursorMoved(image_px, greyValueAt(image_px).value_or(-1));
}

void ImageView::mouseReleaseEvent(QMouseEvent* /*event*/) {
  panning_ = false;
  unsetCursor();
}

void ImageView::mouseDoubleClickEvent(QMouseEvent* /*event*/) { fitToWindow(); }

void ImageView::leaveEvent(QEvent* /*event*/) { emit cursorLeft(); }

}  // namespace waymark::widgets
