// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Named coordinate frames (DESIGN.md, "Frames, units and names"): base (RCS), flange (FCS),
// tool (TCS), camera = left camera (CCS), right camera, marker i (MCS_i), object (OCS), plate,
// workstation. A Pose carries the frames it maps between so that composition can check itself.

#include <compare>
#include <cstdint>
#include <string>

namespace waymark {

enum class FrameKind : std::uint8_t {
  kUnspecified,  // a bare transform; composes with anything
  kBase,         // robot base, RCS
  kFlange,       // robot flange, FCS
  kTool,         // tool centre point, TCS
  kCamera,       // left camera, CCS
  kRightCamera,  // right camera of the stereo pair
  kMarker,       // 3D marker i, MCS_i (index = marker id)
  kObject,       // workpiece, OCS
  kPlate,        // calibration plate
  kWorkstation,  // workstation (table) frame
  kWorld,        // simulator world
};

// A frame kind plus an index that tells markers (or plates) apart; index 0 for unique frames.
struct Frame {
  FrameKind kind = FrameKind::kUnspecified;
  std::int32_t index = 0;

  constexpr bool IsSpecified() const { return kind != FrameKind::kUnspecified; }
  constexpr auto operator<=>(const Frame&) const = default;

  static constexpr Frame Unspecified() { return {}; }
  static constexpr Frame Base() { return {FrameKind::kBase, 0}; }
  static constexpr Frame Flange() { return {FrameKind::kFlange, 0}; }
  static constexpr Frame Tool() { return {FrameKind::kTool, 0}; }
  static constexpr Frame Camera() { return {FrameKind::kCamera, 0}; }
  static constexpr Frame RightCamera() { return {FrameKind::kRightCamera, 0}; }
  static constexpr Frame Marker(std::int32_t id) { return {FrameKind::kMarker, id}; }
  static constexpr Frame Object() { return {FrameKind::kObject, 0}; }
  static constexpr Frame Plate(std::int32_t id = 0) { return {FrameKind::kPlate, id}; }
  static constexpr Frame Workstation() { return {FrameKind::kWorkstation, 0}; }
  static constexpr Frame World() { return {FrameKind::kWorld, 0}; }
};

// "base", "marker_7", "unspecified".
std::string ToString(Frame frame);

}  // namespace waymark
