// SPDX-License-Identifier: GPL-3.0-or-later
// SHA-256 against the FIPS 180-4 example vectors.
#include "engine/store/content_hash.h"

#include <gtest/gtest.h>

namespace waymark::store {
namespace {

TEST(ContentHash, MatchesFipsVectors) {
  EXPECT_EQ(Sha256Hex(std::string_view("")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex(std::string_view("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(std::string_view("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(ContentHash, RecognisesHashes) {
  EXPECT_TRUE(IsContentHash(Sha256Hex(std::string_view("x"))));
  EXPECT_FALSE(IsContentHash("abc"));
  EXPECT_FALSE(IsContentHash(std::string(64, 'A')));  // upper case is not our spelling
  EXPECT_FALSE(IsContentHash(std::string(63, 'a') + "g"));
}

}  // namespace
}  // namespace waymark::store
