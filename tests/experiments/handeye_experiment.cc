// SPDX-License-Identifier: GPL-3.0-or-later
#include "tests/experiments/handeye_experiment.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/core/units.h"
#include "engine/workflows/hand_eye_session.h"
#include "tests/experiments/sim_cell.h"

namespace waymark::experiments {

ExperimentReport RunHandEyeExperiment(const HandEyeExperimentOptions& options) {
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream md;
  md << "| robot | poses | used | X err [mm] | X err [deg] | chain mean X/Y/Z [mm] | chain mean rot "
        "[deg] | chain max [mm] | chain max rot [deg] |\n"
     << "|---|---|---|---|---|---|---|---|---|\n";
  for (const bool perfect : options.perfect_robot) {
    for (const int poses : options.pose_counts) {
      SimCellOptions cell_options;
      cell_options.width_px = options.width_px;
      cell_options.height_px = options.height_px;
      cell_options.perfect_robot = perfect;
      cell_options.seed = options.seed;
      SimCell cell = MakePlateCell(cell_options);
      HandEyeSessionOptions session_options;
      session_options.plan.pose_count = poses;
      session_options.plan.candidates = std::max(800, 10 * poses);
      Vector6d nominal;  // a drawing's hand-eye, a few mm / degrees off the truth
      nominal << 70.0, 122.0, -55.0, 12.0, -8.5, 3.0;
      HandEyeSession session(*cell.robot, *cell.cameras, cell.rig, CirclePlate{},
                             Pose::FromXyzMmEulerDeg(nominal).inverse(), robot::Ur10Kinematics{},
                             [&cell](double s) { cell.robot->AdvanceClock(s); }, session_options);
      const HandEyeSessionResult r = session.Run();
      nlohmann::json row = {{"robot", perfect ? "perfect" : "default errors"},
                            {"poses", poses},
                            {"status", ToString(r.status)},
                            {"message", r.message}};
      if (r.status == HandEyeSessionStatus::kOk) {
        const HandEyeResult& c = r.calibration;
        const PoseDifference dx = Difference(c.flange_from_camera, cell.scenario.rig.flange_from_camera);
        double mean_x = 0, mean_y = 0, mean_z = 0;
        for (const ChainError& e : c.chain_errors) {
          mean_x += std::abs(e.x_mm);
          mean_y += std::abs(e.y_mm);
          mean_z += std::abs(e.z_mm);
        }
        const double n = std::max<std::size_t>(1, c.chain_errors.size());
        const Vector6d x6 = c.flange_from_camera.inverse().ToXyzMmEulerDeg();  // as Table 34: ^cT_f
        row["poses_used"] = r.poses_with_plate;
        row["camera_from_flange_mm_deg"] = {x6[0], x6[1], x6[2], x6[3], x6[4], x6[5]};
        row["x_error_mm"] = MmFromM(dx.translation_m);
        row["x_error_deg"] = DegFromRad(dx.rotation_rad);
        row["chain_mean_abs_xyz_mm"] = {mean_x / n, mean_y / n, mean_z / n};
        row["chain_mean_rotation_deg"] = c.mean_chain_rotation_deg;
        row["chain_max_translation_mm"] = c.max_chain_translation_mm;
        row["chain_max_rotation_deg"] = c.max_chain_rotation_deg;
        char line[400];
        std::snprintf(line, sizeof(line),
                      "| %s | %d | %d | %.4f | %.4f | %.2f / %.2f / %.2f | %.3f | %.2f | %.3f |\n",
                      perfect ? "perfect" : "default", poses, r.poses_with_plate,
                      MmFromM(dx.translation_m), DegFromRad(dx.rotation_rad), mean_x / n,
                      mean_y / n, mean_z / n, c.mean_chain_rotation_deg, c.max_chain_translation_mm,
                      c.max_chain_rotation_deg);
        md << line;
      } else {
        md << "| " << (perfect ? "perfect" : "default") << " | " << poses << " | - | "
           << ToString(r.status) << " | | | | | |\n";
      }
      rows.push_back(row);
    }
  }
  md << "\nThesis Table 35 (60 poses, real UR10): chain mean 0.91 / 0.51 / 1.71 mm, "
        "0.13-0.14 deg; max 3.03 / 1.43 / 4.97 mm, 0.45-0.58 deg.\n";
  const nlohmann::json root = {{"experiment", "handeye"},
                               {"thesis_section", "5.7.2"},
                               {"resolution_px", {options.width_px, options.height_px}},
                               {"seed", options.seed},
                               {"rows", rows}};
  return {root.dump(2) + "\n", md.str()};
}

}  // namespace waymark::experiments
