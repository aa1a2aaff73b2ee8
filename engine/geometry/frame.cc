// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/geometry/frame.h"

namespace waymark {

std::string ToString(Frame frame) {
  switch (frame.kind) {
    case FrameKind::kUnspecified:
      return "unspecified";
    case FrameKind::kBase:
      return "base";
    case FrameKind::kFlange:
      return "flange";
    case FrameKind::kTool:
      return "tool";
    case FrameKind::kCamera:
      return "camera";
    case FrameKind::kRightCamera:
      return "right_camera";
    case FrameKind::kMarker:
      return "marker_" + std::to_string(frame.index);
    case FrameKind::kObject:
      return "object";
    case FrameKind::kPlate:
      return frame.index == 0 ? "plate" : "plate_" + std::to_string(frame.index);
    case FrameKind::kWorkstation:
      return "workstation";
    case FrameKind::kWorld:
      return "world";
  }
  return "unknown";
}

}  // namespace waymark
