// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Output helpers shared by the waymark-cli commands: progress lines on stderr, JSON files and
// the JSON form of a pose (mm, UR rotation vector, thesis Euler angles) and of a verdict.

#include <filesystem>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/core/progress.h"
#include "engine/geometry/pose.h"
#include "engine/workflows/verdict.h"

namespace waymark::cli {

// "[ 40%] stage" on stderr, one line per new stage (and per 5 % within a long stage). Finish()
// prints the closing "[100%] done" line, so a finished command never stops short of 100 %.
class StderrProgress final : public ProgressSink {
 public:
  explicit StderrProgress(std::ostream& err) : err_(err) {}
  void Report(double fraction, std::string_view stage) override;
  void Finish();

 private:
  std::ostream& err_;
  std::string last_stage_;
  int last_step_ = -1;
};

// Writes `root` (2-space indent) to `path`, creating its directory. EnvironmentError(kFileSystem)
// when it cannot be written.
void WriteJson(const std::filesystem::path& path, const nlohmann::json& root);

// {"xyz_mm": [...], "rotvec_rad": [...], "abg_deg": [...]} (Euler angles as the thesis, Eq. 4-7).
nlohmann::json PoseJson(const Pose& pose);

// {"level": "good|usable|not_good_enough", "reasons": [{level, rule, source, value, limit, unit,
// message}]}: a session's verdict with every reason.
nlohmann::json VerdictJson(const workflows::Verdict& verdict);

}  // namespace waymark::cli
