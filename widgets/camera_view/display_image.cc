// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/camera_view/display_image.h"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/core/errors.h"

namespace waymark::widgets {

int DisplayReductionFactor(int width, int height, const QSize& max_size) {
  if (max_size.width() <= 0 || max_size.height() <= 0) return 1;
  int k = 1;
  while (width / k > max_size.width() || height / k > max_size.height()) ++k;
  return k;
}

QImage DownscaleForDisplay(const Image8& image, const QSize& max_size) {
  Require(image.width > 0 && image.height > 0, "Image8: width and height must be positive");
  Require(image.pixels.size() == static_cast<std::size_t>(image.width) * image.height,
          "Image8.pixels: size must equal width * height");
  const int k = DisplayReductionFactor(image.width, image.height, max_size);
  const int out_width = image.width / k;
  const int out_height = image.height / k;
  QImage out(out_width, out_height, QImage::Format_Grayscale8);
  const std::uint32_t area = static_cast<std::uint32_t>(k) * static_cast<std::uint32_t>(k);
  std::vector<std::uint32_t> sums(static_cast<std::size_t>(out_width));
  for (int oy = 0; oy < out_height; ++oy) {
    std::fill(sums.begin(), sums.end(), 0U);
    for (int dy = 0; dy < k; ++dy) {
      const std::uint8_t* row =
          image.pixels.data() + static_cast<std::size_t>(oy * k + dy) * image.width;
      for (int ox = 0; ox < out_width; ++ox) {
        const std::uint8_t* block = row + static_cast<std::size_t>(ox) * k;
        std::uint32_t s = 0;
        for (int dx = 0; dx < k; ++dx) s += block[dx];
        sums[static_cast<std::size_t>(ox)] += s;
      }
    }
    uchar* out_row = out.scanLine(oy);
    for (int ox = 0; ox < out_width; ++ox) {
      out_row[ox] = static_cast<uchar>((sums[static_cast<std::size_t>(ox)] + area / 2) / area);
    }
  }
  return out;
}

QImage PrepareForDisplay(const Image8& image, const QSize& target_size, QSize* covered_px) {
  QImage reduced = DownscaleForDisplay(image, target_size);
  const int k = DisplayReductionFactor(image.width, image.height, target_size);
  if (covered_px != nullptr) *covered_px = QSize(reduced.width() * k, reduced.height() * k);
  if (target_size.width() > 0 && target_size.height() > 0 &&
      reduced.size() != reduced.size().scaled(target_size, Qt::KeepAspectRatio)) {
    reduced = reduced.scaled(target_size, Qt::KeepAspectRatio, Qt::SmoothTransformation);
  }
  return reduced.convertToFormat(QImage::Format_RGB32);
}

QImage WrapImage(std::shared_ptr<const Image8> image) {
  if (image == nullptr || image->empty()) return {};
  // QImage's cleanup function owns a copy of the shared pointer until the QImage goes away.
  auto* keep_alive = new std::shared_ptr<const Image8>(image);
  return QImage(
      image->pixels.data(), image->width, image->height, image->width, QImage::Format_Grayscale8,
      [](void* info) { delete static_cast<std::shared_ptr<const Image8>*>(info); }, keep_alive);
}

}  // namespace waymark::widgets
