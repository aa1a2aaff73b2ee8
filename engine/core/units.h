// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Unit conversions. Internal units are SI (metres, radians); reports, tables and the UI use mm
// and degrees, and names carry non-SI units (`tol_mm`, `angle_deg`).

#include <numbers>

namespace waymark {

inline constexpr double kMmPerM = 1000.0;
inline constexpr double kPi = std::numbers::pi;

constexpr double MmFromM(double metres) { return metres * kMmPerM; }
constexpr double MFromMm(double millimetres) { return millimetres / kMmPerM; }
constexpr double DegFromRad(double radians) { return radians * 180.0 / kPi; }
constexpr double RadFromDeg(double degrees) { return degrees * kPi / 180.0; }

}  // namespace waymark
