// SPDX-License-Identifier: GPL-3.0-or-later
#include "engine/detection/stereo_detection.h"

namespace waymark::detection {

const char* ToString(StereoMethod method) {
  switch (method) {
    case StereoMethod::kSbm:
      return "sbm";
    case StereoMethod::kSot:
      return "sbm-sot";
    case StereoMethod::kEct:
      return "sbm-ect";
    case StereoMethod::kJoint:
      return "joint";
  }
  return "unknown";
}

std::optional<StereoMethod> StereoMethodFromString(const std::string& text) {
  for (StereoMethod method :
       {StereoMethod::kSbm, StereoMethod::kSot, StereoMethod::kEct, StereoMethod::kJoint}) {
    if (text == ToString(method)) return method;
  }
  return std::nullopt;
}

}  // namespace waymark::detection
