// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Strong ids: Id<MarkerTag> and Id<WorkstationTag> are different types, so one cannot be passed
// where the other is expected. The default-constructed id is invalid.

#include <compare>
#include <cstdint>
#include <functional>
#include <ostream>

namespace waymark {

template <typename Tag>
class Id {
 public:
  using ValueType = std::int64_t;
  static constexpr ValueType kInvalidValue = -1;

  constexpr Id() = default;
  constexpr explicit Id(ValueType value) : value_(value) {}

  constexpr ValueType value() const { return value_; }
  constexpr bool IsValid() const { return value_ != kInvalidValue; }

  constexpr auto operator<=>(const Id&) const = default;

 private:
  ValueType value_ = kInvalidValue;
};

template <typename Tag>
std::ostream& operator<<(std::ostream& out, Id<Tag> id) {
  return out << id.value();
}

}  // namespace waymark

template <typename Tag>
struct std::hash<waymark::Id<Tag>> {
  std::size_t operator()(waymark::Id<Tag> id) const noexcept {
    return std::hash<std::int64_t>{}(id.value());
  }
};
