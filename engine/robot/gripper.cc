// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/robot/gripper.h"

namespace waymark::robot {

std::string ToString(GripperState state) {
  switch (state) {
    case GripperState::kOpen:
      return "open";
    case GripperState::kClosed:
      return "closed";
    case GripperState::kHolding:
      return "holding";
    case GripperState::kError:
      return "error";
  }
  return "unknown";
}

}  // namespace waymark::robot
