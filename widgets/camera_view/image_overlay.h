// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// ImageOverlay: what an image view draws over a camera image — points, crosses with ids,
// polylines/contours, text and epipolar lines — in raw image pixel coordinates with the
// convention of engine/camera/camera_model.h (centre of the top-left pixel at (0, 0)). Later
// issues fill it with detections and projected CAD contours.

#include <QColor>
#include <QLineF>
#include <QPointF>
#include <QString>
#include <optional>
#include <vector>

namespace waymark::widgets {

struct OverlayPoint {
  QPointF pixel;  // image pixels
  QColor color = Qt::green;
  double radius_px = 3.0;  // screen pixels (does not scale with zoom)
};

struct OverlayCross {
  QPointF pixel;  // image pixels
  int id = -1;    // drawn next to the cross when >= 0
  QColor color = Qt::red;
  double half_size_px = 7.0;  // screen pixels
};

struct OverlayPolyline {
  std::vector<QPointF> pixels;  // image pixels
  bool closed = false;          // true: contour (last point joins the first)
  QColor color = Qt::cyan;
  double width_px = 1.5;  // screen pixels
};

struct OverlayText {
  QPointF pixel;  // image pixels, baseline start
  QString text;
  QColor color = Qt::yellow;
};

// The line a*u + b*v + c = 0 in image pixels (e.g. l = F^T x' of a point in the other image).
struct OverlayEpipolarLine {
  double a = 0.0;
  double b = 1.0;
  double c = 0.0;
  QColor color = QColor(255, 128, 255);
  double width_px = 1.0;  // screen pixels
};

struct ImageOverlay {
  std::vector<OverlayPoint> points;
  std::vector<OverlayCross> crosses;
  std::vector<OverlayPolyline> polylines;
  std::vector<OverlayText> texts;
  std::vector<OverlayEpipolarLine> epipolar_lines;

  bool empty() const {
    return points.empty() && crosses.empty() && polylines.empty() && texts.empty() &&
           epipolar_lines.empty();
  }
};

// The part of the line a*u + b*v + c = 0 inside the image's pixel area
// [-0.5, width - 0.5] x [-0.5, height - 0.5]; nullopt when it misses the image or (a, b) = 0.
std::optional<QLineF> ClipLineToImage(const OverlayEpipolarLine& line, int width, int height);

}  // namespace waymark::widgets
