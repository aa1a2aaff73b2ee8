// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Turning camera images into something a widget can paint: a box-filtered downscale for display
// (run on a worker thread, never on the GUI thread) and a zero-copy QImage view of a full image.

#include <QImage>
#include <QSize>
#include <memory>

#include "engine/camera/frame_pair.h"

namespace waymark::widgets {

// The integer reduction factor k >= 1 so that (width / k, height / k) fits into `max_size`.
// A non-positive max_size means "no limit" (k = 1).
int DisplayReductionFactor(int width, int height, const QSize& max_size);

// Averages k x k blocks (k = DisplayReductionFactor) into a Format_Grayscale8 image of
// width / k x height / k pixels (the last partial blocks are dropped). Throws
// std::invalid_argument when the image's pixel count does not match its size.
QImage DownscaleForDisplay(const Image8& image, const QSize& max_size);

// What the worker thread hands to the GUI: `image` box-filtered (DownscaleForDisplay), then
// smoothly scaled to fit `target_size` exactly (aspect ratio kept) and converted to
// Format_RGB32, so that painting a fitted view is a plain copy. `covered_px` receives the part of
// the raw image the result shows, from its top-left corner (whole k x k blocks).
QImage PrepareForDisplay(const Image8& image, const QSize& target_size, QSize* covered_px);

// A QImage that shares `image`'s pixels (no copy) and keeps them alive.
QImage WrapImage(std::shared_ptr<const Image8> image);

}  // namespace waymark::widgets
