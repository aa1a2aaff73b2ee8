// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/calibration/stereo_perspective.h"

#include "engine/calibration/hand_eye.h"

namespace waymark::calibration {

std::optional<Pose> CorrectStereoMarkCentres(const StereoRig& rig, const CirclePlate& plate,
                                             PlateDetection& left, PlateDetection& right) {
  const auto camera_from_plate =
      PlatePoseFromStereo(rig, plate.MarkCentres(), left.ToObservation(), right.ToObservation());
  if (!camera_from_plate) return std::nullopt;
  const Pose p = camera_from_plate->WithFrames({}, {});
  CorrectMarkCentres(left, plate, rig.left(), p);
  CorrectMarkCentres(right, plate, rig.right(), rig.right_from_left().WithFrames({}, {}) * p);
  return camera_from_plate;
}

}  // namespace waymark::calibration
