// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// SHA-256 (FIPS 180-4) of a byte buffer, as 64 lowercase hex digits: the content hash that
// names image files and identifies CAD model files in the store.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace waymark::store {

std::string Sha256Hex(std::span<const std::uint8_t> bytes);
std::string Sha256Hex(std::string_view bytes);

// True for 64 lowercase hex digits.
bool IsContentHash(std::string_view text);

}  // namespace waymark::store
