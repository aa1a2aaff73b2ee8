// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/camera_view/image_overlay.h"

#include <algorithm>
#include <cmath>

namespace waymark::widgets {

std::optional<QLineF> ClipLineToImage(const OverlayEpipolarLine& line, int width, int height) {
  const double norm = std::hypot(line.a, line.b);
  if (!(norm > 0.0) || width <= 0 || height <= 0) return std::nullopt;
  const double u0 = -0.5;
  const double v0 = -0.5;
  const double u1 = width - 0.5;
  const double v1 = height - 0.5;
  // Intersections with the four borders, kept when they lie on the border segment.
  std::vector<QPointF> hits;
  const auto add = [&hits](double u, double v) {
    for (const QPointF& h : hits) {
      if (std::abs(h.x() - u) < 1e-9 && std::abs(h.y() - v) < 1e-9) return;
    }
    hits.emplace_back(u, v);
  };
  constexpr double kEps = 1e-9;
  if (std::abs(line.b) > kEps) {
    for (double u : {u0, u1}) {
      const double v = -(line.a * u + line.c) / line.b;
      if (v >= v0 - kEps && v <= v1 + kEps) add(u, std::clamp(v, v0, v1));
    }
  }
  if (std::abs(line.a) > kEps) {
    for (double v : {v0, v1}) {
      const double u = -(line.b * v + line.c) / line.a;
      if (u >= u0 - kEps && u <= u1 + kEps) add(std::clamp(u, u0, u1), v);
    }
  }
  if (hits.size() < 2) return std::nullopt;
  // With a line through a corner there can be three hits: take the two farthest apart.
  QLineF best(hits[0], hits[1]);
  for (std::size_t i = 0; i < hits.size(); ++i) {
    for (std::size_t j = i + 1; j < hits.size(); ++j) {
      if (QLineF(hits[i], hits[j]).length() > best.length()) best = QLineF(hits[i], hits[j]);
    }
  }
  return best;
}

}  // namespace waymark::widgets
