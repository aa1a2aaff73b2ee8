// SPDX-License-Identifier: GPL-3.0-or-later
#include "app/cli/cli_output.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <ostream>

#include "engine/core/errors.h"

namespace waymark::cli {

void StderrProgress::Report(double fraction, std::string_view stage) {
  const int step = static_cast<int>(std::floor(20.0 * fraction));
  if (stage == last_stage_ && step == last_step_) return;
  last_stage_ = std::string(stage);
  last_step_ = step;
  char percent[16];
  std::snprintf(percent, sizeof(percent), "[%3d%%] ", static_cast<int>(100.0 * fraction + 0.5));
  err_ << percent << stage << "\n";
}

void StderrProgress::Finish() { Report(1.0, "done"); }

void WriteJson(const std::filesystem::path& path, const nlohmann::json& root) {
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path);
  out << root.dump(2) << "\n";
  if (!out) throw EnvironmentError(EnvironmentKind::kFileSystem, "cannot write " + path.string());
}

nlohmann::json PoseJson(const Pose& pose) {
  const Eigen::Vector3d t = pose.translation() * 1000.0;
  const Eigen::Vector3d r = pose.RotationVector();
  const Vector6d e = pose.ToXyzMmEulerDeg();
  return {{"xyz_mm", {t.x(), t.y(), t.z()}},
          {"rotvec_rad", {r.x(), r.y(), r.z()}},
          {"abg_deg", {e[3], e[4], e[5]}}};
}

nlohmann::json VerdictJson(const workflows::Verdict& verdict) {
  nlohmann::json reasons = nlohmann::json::array();
  for (const workflows::VerdictReason& r : verdict.reasons()) {
    reasons.push_back({{"level", std::string(workflows::ToString(r.level))},
                       {"rule", r.rule},
                       {"source", r.source},
                       {"value", r.value},
                       {"limit", r.limit},
                       {"unit", r.unit},
                       {"message", r.message}});
  }
  return {{"level", std::string(workflows::ToString(verdict.level()))}, {"reasons", reasons}};
}

}  // namespace waymark::cli
