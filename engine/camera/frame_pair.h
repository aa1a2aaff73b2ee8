// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// FramePair: one synchronised grab of the stereo pair (left = camera frame CCS, right), 8-bit
// grey images with their acquisition metadata; and the Image8 buffer type the engine uses.

#include <chrono>
#include <cstdint>
#include <vector>

namespace waymark {

// Row-major 8-bit grey image, tightly packed (stride == width).
struct Image8 {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  // width * height values

  Image8() = default;
  Image8(int w, int h, std::uint8_t fill = 0)
      : width(w), height(h), pixels(static_cast<std::size_t>(w) * h, fill) {}
  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y) * width + x]; }
  std::uint8_t& at(int x, int y) { return pixels[static_cast<std::size_t>(y) * width + x]; }
  bool empty() const { return pixels.empty(); }
};

struct FrameMetadata {
  std::uint64_t sequence = 0;             // frame counter of this camera
  std::chrono::nanoseconds timestamp{0};  // exposure start, camera clock
  double exposure_us = 0.0;               // exposure time, microseconds
  double gain_db = 0.0;                   // analogue gain, dB
};

struct FramePair {
  Image8 left;
  Image8 right;
  FrameMetadata left_meta;
  FrameMetadata right_meta;
  std::uint64_t pair_id = 0;  // increases by one per grabbed pair
};

}  // namespace waymark
