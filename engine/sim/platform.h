// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The simulated mobile platform (DESIGN.md "Simulator"): each docking at a workstation puts the
// robot base at a new random pose around the nominal docking pose — uniform ±translation in X/Y
// of the workstation frame, ±rotation about the vertical, a small tilt for an uneven floor. The
// simulator keeps the true workstation_from_base (ground truth, never given to the algorithms,
// which must find the workstation again through the markers). Metres and radians.

#include <cstdint>

#include "engine/geometry/pose.h"
#include "engine/sim/robot_options.h"

namespace waymark::sim {

class Platform {
 public:
  // Throws std::invalid_argument listing every problem of `options`. Until the first Dock() the
  // base stands exactly at `nominal_workstation_from_base`.
  Platform(const DockingOptions& options, std::uint64_t seed,
           const Pose& nominal_workstation_from_base = Pose::Identity(Frame::Workstation(),
                                                                      Frame::Base()));

  // Drives away and docks again: a new random base pose. Returns the docking number (1, 2, ...).
  int Dock();

  // Ground truth: where the base really is after the last docking.
  const Pose& TrueWorkstationFromBase() const { return true_workstation_from_base_; }
  const Pose& nominal_workstation_from_base() const { return nominal_; }
  int dock_count() const { return dock_count_; }

 private:
  DockingOptions options_;
  std::uint64_t seed_;
  Pose nominal_;
  Pose true_workstation_from_base_;
  int dock_count_ = 0;
};

}  // namespace waymark::sim
