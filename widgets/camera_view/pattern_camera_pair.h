// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// PatternCameraPair: a STAND-IN CameraPair that produces a moving synthetic test pattern (a
// drifting grating, a moving disk, a frame counter in binary blocks; the right image is the left
// one shifted by a fixed disparity). It lets the GUI and its tests run the live camera view until
// engine/sim's SimulatedCameraPair (the physically plausible renderer of the demo cell) lands;
// it is not a simulation of anything. Deterministic: the pattern depends only on the pair id.

#include <chrono>
#include <mutex>
#include <string>
#include <vector>

#include "engine/camera/camera_pair.h"

namespace waymark::widgets {

struct PatternCameraPairOptions {
  int width = 2560;             // pixels per image (thesis camera: 2560 x 2048)
  int height = 2048;            // pixels
  double max_rate_hz = 0.0;     // grabs per second at most; 0 = as fast as the pattern is drawn
  int disparity_px = 48;        // the right image shows the scene this many pixels further left
  int motion_px_per_frame = 6;  // how far the grating and the disk move per grabbed pair

  // Every problem at once, each naming the field, its value and the rule.
  std::vector<std::string> Validate() const;
};

class PatternCameraPair : public CameraPair {
 public:
  // Throws std::invalid_argument listing Validate()'s problems.
  explicit PatternCameraPair(PatternCameraPairOptions options = {});

  void Open() override;
  void Close() override;
  CameraPairStatus Status() const override;
  FramePair Grab() override;
  void SetExposureUs(double exposure_us) override;
  double ExposureUs() const override;
  void SetGainDb(double gain_db) override;
  double GainDb() const override;
  int Width() const override { return options_.width; }
  int Height() const override { return options_.height; }

  // The bit pattern the counter blocks of a pair show (pair_id modulo 2^16), for tests.
  static constexpr int kCounterBits = 16;
  static constexpr int kCounterBlockPx = 8;

 private:
  void Draw(std::uint64_t frame, int motion_px, int disparity_px, Image8& image) const;

  PatternCameraPairOptions options_;
  mutable std::mutex mutex_;
  bool open_ = false;
  double exposure_us_ = 10000.0;
  double gain_db_ = 0.0;
  std::uint64_t next_pair_id_ = 1;
  std::chrono::steady_clock::time_point next_grab_time_{};
  std::vector<std::int16_t> column_profile_;  // grating values, length width + period
  std::vector<std::int16_t> row_profile_;     // vertical ramp, length height
};

}  // namespace waymark::widgets
