// SPDX-License-Identifier: GPL-3.0-or-later
#include "widgets/camera_view/pattern_camera_pair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <sstream>
#include <thread>

#include "engine/core/errors.h"

namespace waymark::widgets {
namespace {

constexpr int kGratingPeriodPx = 160;

}  // namespace

std::vector<std::string> PatternCameraPairOptions::Validate() const {
  std::vector<std::string> problems;
  const auto add = [&problems](const std::string& field, double value, const std::string& rule) {
    std::ostringstream text;
    text << "PatternCameraPairOptions." << field << " = " << value << ": " << rule;
    problems.push_back(text.str());
  };
  if (width < 64) add("width", width, "must be at least 64 pixels");
  if (height < 64) add("height", height, "must be at least 64 pixels");
  if (!(max_rate_hz >= 0.0) || !std::isfinite(max_rate_hz)) {
    add("max_rate_hz", max_rate_hz, "must be finite and >= 0 (0 = unlimited)");
  }
  if (disparity_px < 0 || disparity_px >= width / 2) {
    add("disparity_px", disparity_px, "must be in [0, width / 2)");
  }
  if (motion_px_per_frame < 0) add("motion_px_per_frame", motion_px_per_frame, "must be >= 0");
  return problems;
}

PatternCameraPair::PatternCameraPair(PatternCameraPairOptions options)
    : options_(std::move(options)) {
  const std::vector<std::string> problems = options_.Validate();
  if (!problems.empty()) {
    std::string message;
    for (const std::string& p : problems) message += (message.empty() ? "" : "; ") + p;
    ThrowInvalidArgument(message);
  }
  column_profile_.resize(static_cast<std::size_t>(options_.width + kGratingPeriodPx));
  for (std::size_t x = 0; x < column_profile_.size(); ++x) {
    const double phase = 2.0 * std::numbers::pi * static_cast<double>(x) / kGratingPeriodPx;
    column_profile_[x] = static_cast<std::int16_t>(std::lround(70.0 + 55.0 * std::sin(phase)));
  }
  row_profile_.resize(static_cast<std::size_t>(options_.height));
  for (int y = 0; y < options_.height; ++y) {
    row_profile_[static_cast<std::size_t>(y)] =
        static_cast<std::int16_t>(std::lround(20.0 + 90.0 * y / (options_.height - 1.0)));
  }
}

void PatternCameraPair::Open() {
  std::lock_guard lock(mutex_);
  open_ = true;
  next_grab_time_ = std::chrono::steady_clock::now();
}

void PatternCameraPair::Close() {
  std::lock_guard lock(mutex_);
  open_ = false;
}

CameraPairStatus PatternCameraPair::Status() const {
  std::lock_guard lock(mutex_);
  CameraPairStatus status;
  status.state = open_ ? CameraPairState::kOpen : CameraPairState::kClosed;
  std::ostringstream description;
  description << "test pattern stand-in, " << options_.width << " x " << options_.height
              << " px x2";
  status.description = description.str();
  return status;
}

void PatternCameraPair::SetExposureUs(double exposure_us) {
  Require(std::isfinite(exposure_us) && exposure_us > 0.0, "exposure_us must be positive");
  std::lock_guard lock(mutex_);
  exposure_us_ = exposure_us;
}

double PatternCameraPair::ExposureUs() const {
  std::lock_guard lock(mutex_);
  return exposure_us_;
}

void PatternCameraPair::SetGainDb(double gain_db) {
  Require(std::isfinite(gain_db) && gain_db >= 0.0, "gain_db must be finite and >= 0");
  std::lock_guard lock(mutex_);
  gain_db_ = gain_db;
}

double PatternCameraPair::GainDb() const {
  std::lock_guard lock(mutex_);
  return gain_db_;
}

FramePair PatternCameraPair::Grab() {
  std::uint64_t pair_id = 0;
  double exposure_us = 0.0;
  double gain_db = 0.0;
  std::chrono::steady_clock::time_point wait_until{};
  {
    std::lock_guard lock(mutex_);
    if (!open_) {
      throw EnvironmentError(EnvironmentKind::kCamera,
                             "The test-pattern camera pair is not open. Open it before grabbing.");
    }
    pair_id = next_pair_id_++;
    exposure_us = exposure_us_;
    gain_db = gain_db_;
    if (options_.max_rate_hz > 0.0) {
      wait_until = next_grab_time_;
      const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / options_.max_rate_hz));
      next_grab_time_ = std::max(next_grab_time_ + period, std::chrono::steady_clock::now());
    }
  }
  if (options_.max_rate_hz > 0.0) std::this_thread::sleep_until(wait_until);

  FramePair pair;
  pair.pair_id = pair_id;
  pair.left = Image8(options_.width, options_.height);
  pair.right = Image8(options_.width, options_.height);
  const int motion = static_cast<int>((pair_id * options_.motion_px_per_frame) % kGratingPeriodPx);
  Draw(pair_id, motion, 0, pair.left);
  Draw(pair_id, motion, options_.disparity_px, pair.right);

  // Exposure and gain scale the brightness like a linear sensor (10 ms, 0 dB = nominal).
  const double scale = exposure_us / 10000.0 * std::pow(10.0, gain_db / 20.0);
  if (std::abs(scale - 1.0) > 1e-9) {
    std::array<std::uint8_t, 256> tone{};
    for (int v = 0; v < 256; ++v) {
      tone[static_cast<std::size_t>(v)] =
          static_cast<std::uint8_t>(std::clamp(std::lround(v * scale), 0L, 255L));
    }
    for (Image8* image : {&pair.left, &pair.right}) {
      for (std::uint8_t& p : image->pixels) p = tone[p];
    }
  }
  const auto now = std::chrono::steady_clock::now().time_since_epoch();
  for (FrameMetadata* meta : {&pair.left_meta, &pair.right_meta}) {
    meta->sequence = pair_id;
    meta->timestamp = std::chrono::duration_cast<std::chrono::nanoseconds>(now);
    meta->exposure_us = exposure_us;
    meta->gain_db = gain_db;
  }
  return pair;
}

void PatternCameraPair::Draw(std::uint64_t frame, int motion_px, int disparity_px,
                             Image8& image) const {
  const int shift_px = motion_px + disparity_px;
  const int width = image.width;
  const int height = image.height;
  // Grating + ramp: at most 125 + 110 = 235, so no clamping is needed.
  const std::int16_t* columns = column_profile_.data() + (shift_px % kGratingPeriodPx);
  for (int y = 0; y < height; ++y) {
    std::uint8_t* row = image.pixels.data() + static_cast<std::size_t>(y) * width;
    const std::int16_t base = row_profile_[static_cast<std::size_t>(y)];
    for (int x = 0; x < width; ++x) row[x] = static_cast<std::uint8_t>(columns[x] + base);
  }
  // A bright disk moving on a circle around the image centre (shifted by the disparity).
  const double angle = 0.05 * static_cast<double>(frame);
  const double radius = 0.08 * std::min(width, height);
  const double cx = 0.5 * width + 0.3 * width * std::cos(angle) - disparity_px;
  const double cy = 0.5 * height + 0.3 * height * std::sin(angle);
  const int y0 = std::max(0, static_cast<int>(cy - radius));
  const int y1 = std::min(height - 1, static_cast<int>(cy + radius));
  const int x0 = std::max(0, static_cast<int>(cx - radius));
  const int x1 = std::min(width - 1, static_cast<int>(cx + radius));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double dx = x - cx;
      const double dy = y - cy;
      if (dx * dx + dy * dy <= radius * radius) image.at(x, y) = 250;
    }
  }
  // Frame counter: kCounterBits blocks along the top edge, white = 1, black = 0.
  const int block = kCounterBlockPx;
  for (int bit = 0; bit < kCounterBits && (bit + 1) * block <= width; ++bit) {
    const std::uint8_t value = ((frame >> bit) & 1U) != 0 ? 255 : 0;
    for (int y = 0; y < std::min(block, height); ++y) {
      for (int x = bit * block; x < (bit + 1) * block; ++x) image.at(x, y) = value;
    }
  }
}

}  // namespace waymark::widgets
