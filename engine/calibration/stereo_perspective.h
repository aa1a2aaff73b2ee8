// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Perspective correction of one stereo view of the circle-mark plate with a finished stereo
// calibration (the hand-eye capture, the hand-eye session): the plate pose measured from the
// uncorrected ellipse centres (PlatePoseFromStereo) predicts the ellipse-centre bias well enough,
// so CorrectMarkCentres (plate_detection.h) is applied in both cameras at that pose.
//
// Frames: camera_from_plate is the left camera's; the right camera's pose follows through
// right_from_left. Metres.

#include <optional>

#include "engine/calibration/plate.h"
#include "engine/calibration/plate_detection.h"
#include "engine/camera/stereo_rig.h"
#include "engine/geometry/pose.h"

namespace waymark::calibration {

// Corrects `left` and `right` (both found) in place. Returns the left camera_from_plate used for
// the prediction; nullopt (detections unchanged) when the plate pose could not be measured.
std::optional<Pose> CorrectStereoMarkCentres(const StereoRig& rig, const CirclePlate& plate,
                                             PlateDetection& left, PlateDetection& right);

}  // namespace waymark::calibration
