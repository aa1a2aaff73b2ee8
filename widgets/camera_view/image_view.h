// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// ImageView: one camera image with zoom (wheel, about the cursor), pan (left drag), fit
// (double click) and an overlay. When zoomed out it paints the display-scaled image made by the
// worker thread; when zoomed in past that resolution it paints only the visible part of the raw
// image, so true pixels can be inspected without converting the whole 5 MP image on the GUI
// thread. Reports the image pixel and grey value under the cursor.
//
// Coordinates: image pixels as in engine/camera/camera_model.h (pixel (i, j) covers
// [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]); widget = offset + (image + 0.5) * zoom.

#include <QImage>
#include <QPointF>
#include <QWidget>
#include <memory>
#include <optional>

#include "engine/camera/frame_pair.h"
#include "widgets/camera_view/image_overlay.h"

namespace waymark::widgets {

class ImageView : public QWidget {
  Q_OBJECT

 public:
  explicit ImageView(QWidget* parent = nullptr);

  // `display` shows the raw pixels [0, covered_px) of `raw`, scaled down (PrepareForDisplay).
  void setImage(const QImage& display, const QSize& covered_px, std::shared_ptr<const Image8> raw);
  void setOverlay(ImageOverlay overlay);
  const ImageOverlay& overlay() const { return overlay_; }

  // Size of the raw image in pixels (empty before the first image).
  QSize imageSize() const;
  // Screen pixels per image pixel.
  double zoom() const { return zoom_; }
  // Zooms keeping the image point under `anchor` (widget coordinates) in place.
  void setZoom(double zoom, const QPointF& anchor);
  void fitToWindow();
  bool isFitted() const { return fitted_; }

  QPointF imageToWidget(const QPointF& image_px) const;
  QPointF widgetToImage(const QPointF& widget_point) const;
  // Grey value of the raw pixel containing `image_px`; nullopt outside the image.
  std::optional<int> greyValueAt(const QPointF& image_px) const;

  // Diagnostics: paint events handled and the GUI-thread time they took in total (ms).
  int paintCount() const { return paint_count_; }
  double totalPaintMs() const { return total_paint_ms_; }

 signals:
  void cursorMoved(QPointF image_px, int grey_value);  // grey_value -1 outside the image
  void cursorLeft();

 protected:
  void paintEvent(QPaintEvent* event) override;
  void resizeEvent(QResizeEvent* event) override;
  void wheelEvent(QWheelEvent* event) override;
  void mousePressEvent(QMouseEvent* event) override;
  void mouseMoveEvent(QMouseEvent* event) override;
  void mouseReleaseEvent(QMouseEvent* event) override;
  void mouseDoubleClickEvent(QMouseEvent* event) override;
  void leaveEvent(QEvent* event) override;

 private:
  void paintImage();
  void paintOverlay(class QPainter& painter) const;

  QImage display_;
  QSize covered_px_;
  std::shared_ptr<const Image8> raw_;
  QImage raw_view_;  // shares raw_'s pixels
  ImageOverlay overlay_;
  double zoom_ = 1.0;
  QPointF offset_;  // widget position of the image's top-left pixel corner (-0.5, -0.5)
  bool fitted_ = true;
  bool panning_ = false;
  QPointF pan_last_;
  int paint_count_ = 0;
  double total_paint_ms_ = 0.0;
};

}  // namespace waymark::widgets
