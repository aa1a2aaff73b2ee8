// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Small text helpers shared by reports and messages: fixed-point numbers and joined lists.

#include <string>
#include <string_view>
#include <vector>

namespace waymark {

// `value` with exactly `digits` digits after the point ("0.071"); "nan"/"inf" as printf prints.
std::string Fixed(double value, int digits);

// The parts with `separator` between them ("a, b, c").
std::string Join(const std::vector<std::string>& parts, std::string_view separator = ", ");

}  // namespace waymark
