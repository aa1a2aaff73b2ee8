// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The 3D Fiducial Propeller marker (FPM, thesis 4.4.4, Figure 58) as a vector pattern, with the
// ring-code table its detector checks codes against.
//
// Geometry (fractions of the side S of the black square, marker frame: origin at the centre,
// x right, y up, metres): a white quiet zone of 0.1 S around a black square of side S holding
// five white discs of radius R = 0.14 S, the sub-markers. Sub-markers 1..4 sit at the corners
// (-d,-d), (+d,-d), (+d,+d), (-d,+d) with d = 0.3 S (counter-clockwise from (-,-)); the
// identification sub-marker (id >= 5, the marker's id) sits at the centre. Each sub-marker has
//  - a propeller: black quarter discs of radius 0.38 R over the angles [0°, 90°) and
//    [180°, 270°) (measured counter-clockwise from the marker's x axis): a saddle point at the
//    sub-marker centre (Eq. 75) whose edges also fix the reading direction of the ring up to 180°;
//  - a ring code between 0.48 R and 0.78 R: 16 sectors of 22.5°, bit j covering
//    [j * 22.5°, (j + 1) * 22.5°), black for 1;
//  - a white margin from 0.78 R to R so the disc's outline stays a circle.
// Each sub-marker is printed as one feature (moved together by the print tolerance); the black
// square is another.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "engine/pattern/planar_pattern.h"

namespace waymark::pattern {

// Shape of an FPM in fractions of the black square's side (see the file comment).
struct FpmGeometry {
  static constexpr double kQuietZone = 0.1;         // white border outside the square, of S
  static constexpr double kCornerOffset = 0.3;      // d: corner sub-marker centres at ±d S
  static constexpr double kDiscRadius = 0.14;       // R, of S
  static constexpr double kPropellerRadius = 0.38;  // of R
  static constexpr double kCodeInnerRadius = 0.48;  // of R
  static constexpr double kCodeOuterRadius = 0.78;  // of R
  static constexpr int kCodeBits = 16;              // sectors of the ring code
  static constexpr int kFirstMarkerId = 5;          // ids 1..4 are the corner sub-markers
};

// The ring-code lookup table: entry k - 1 is the code of sub-marker id k (ids 1..size()).
// Built deterministically (greedy over all 16-bit words in increasing order): every code has
// 4..12 black bits, and any two codes, each also turned by 180°, differ in at least
// kFpmMinCodeDistance bits (a code and its own 180° turn too). The detector reads a ring up to
// that 180° ambiguity and accepts exact matches only, so up to kFpmMinCodeDistance - 1 misread
// bits can never turn into another valid id.
inline constexpr int kFpmMinCodeDistance = 6;
const std::vector<std::uint16_t>& FpmCodeTable();
// Largest marker id (centre sub-marker) the table supports.
int FpmMaxMarkerId();
// Id of a 16-bit ring word read in pattern orientation (bit j = sector j); nullopt when the
// word is not in the table.
std::optional<int> FpmIdOfCode(std::uint16_t code);
// The word turned by 180° (what a reader sees when it starts at the opposite propeller blade).
std::uint16_t FpmTurnCode(std::uint16_t code);

// Centre of sub-marker `index` (1..4: corners, 5: the centre one), metres, for side size_m.
Eigen::Vector2d FpmSubmarkerCentre(int index, double size_m);
// Layout point names in layout order: "sub_1".."sub_4", "sub_id".
const std::vector<std::string>& FpmPointNames();

// The marker with centre id `id` (kFirstMarkerId..FpmMaxMarkerId()), side size_mm, printed with
// ± tolerance_mm between two features (seeded). Feature points: FpmPointNames(), features 0..4
// (the sub-markers, layout order); the black square is feature 5.
PlanarPattern MakeFpmMarker(int id, double size_mm, double tolerance_mm, std::uint64_t seed);

// One code-bit sector of a sub-marker (index as in FpmSubmarkerCentre) with the given
// reflectance, in nominal geometry: painting it over a marker flips that bit (tests of the
// rejection of corrupted codes use it).
Shape FpmBitSector(int submarker_index, int bit, double size_m, double reflectance);

}  // namespace waymark::pattern
