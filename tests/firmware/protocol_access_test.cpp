// SHA-256 against the FIPS 180 example vectors, the salted maintenance key, and the access
// policy: which commands need UNLOCK, its expiry, and the growing delay after failures.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "firmware/protocol/access_policy.h"
#include "firmware/protocol/sha256.h"

namespace zenith::firmware::protocol {
namespace {

std::string hex(const Sha256Digest& digest) {
  std::string out;
  for (std::byte b : digest) {
    char two[3];
    std::snprintf(two, sizeof(two), "%02x", static_cast<unsigned>(b));
    out += two;
  }
  return out;
}

Sha256Digest hash_of(std::string_view text) {
  Sha256 hash;
  hash.update(text);
  return hash.digest();
}

TEST(Sha256Test, MatchesFipsExampleVectors) {
  EXPECT_EQ(hex(hash_of("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(hex(hash_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(hex(hash_of("")), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256Test, OneMillionAInPiecesOfOddSize) {
  Sha256 hash;
  const std::string piece(997, 'a');
  std::size_t left = 1'000'000;
  while (left > 0) {
    const std::size_t n = left < piece.size() ? left : piece.size();
    hash.update(std::string_view(piece).substr(0, n));
    left -= n;
  }
  EXPECT_EQ(hex(hash.digest()), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

std::array<std::byte, kMaintenanceSaltBytes> test_salt() {
  std::array<std::byte, kMaintenanceSaltBytes> salt;
  for (std::size_t i = 0; i < salt.size(); ++i) salt[i] = static_cast<std::byte>(i);
  return salt;
}

TEST(MaintenanceKeyTest, IsTheHashOfSaltAndCodeAndNeverTheCode) {
  const auto key = make_maintenance_key("1234", test_salt());
  // SHA-256 of the bytes 00..0f followed by "1234" (computed independently).
  EXPECT_EQ(hex(key.hash), "bad0b4f7cae08eb7c1b5acc763a8ed25242e2c9173e81f3f624b1fa5303cf6ce");
  EXPECT_TRUE(maintenance_code_matches(key, "1234"));
  EXPECT_FALSE(maintenance_code_matches(key, "1235"));
  EXPECT_FALSE(maintenance_code_matches(key, "12345"));
  EXPECT_FALSE(maintenance_code_matches(key, ""));
  auto other_salt = test_salt();
  other_salt[0] = std::byte{0xFF};
  EXPECT_NE(make_maintenance_key("1234", other_salt).hash, key.hash);
}

TEST(MaintenanceKeyTest, ConstantTimeEqualComparesEveryByte) {
  const std::array<std::byte, 4> a{std::byte{1}, std::byte{2}, std::byte{3}, std::byte{4}};
  auto b = a;
  EXPECT_TRUE(constant_time_equal(a, b));
  b[3] = std::byte{5};
  EXPECT_FALSE(constant_time_equal(a, b));
  EXPECT_FALSE(constant_time_equal(a, std::span(b).first(3)));
}

constexpr std::int64_t kSecond = 1'000'000'000;

class AccessPolicyTest : public ::testing::Test {
 protected:
  void SetUp() override { policy_.set_key(make_maintenance_key("open-sesame", test_salt())); }
  AccessPolicy policy_;
};

TEST_F(AccessPolicyTest, FactoryCalibrationNeedsUnlockOthersDoNot) {
  const std::int64_t now = 100 * kSecond;
  auto allowed = policy_.authorize(CommandId::kCalFactory, now);
  ASSERT_FALSE(allowed.ok());
  EXPECT_EQ(allowed.error(), NakCode::kLocked);
  EXPECT_FALSE(policy_.authorize(CommandId::kCalRestore, now).ok());
  EXPECT_FALSE(policy_.authorize(CommandId::kSetOptics, now).ok());
  for (CommandId id : {CommandId::kCalSelf, CommandId::kCalStatus, CommandId::kSetWeather,
                       CommandId::kGetOptics, CommandId::kUnlock}) {
    EXPECT_TRUE(policy_.authorize(id, now).ok());
  }
}

TEST_F(AccessPolicyTest, UnlockLastsItsValidityThenExpires) {
  const std::int64_t now = 100 * kSecond;
  ASSERT_TRUE(policy_.unlock("open-sesame", now).ok());
  EXPECT_TRUE(policy_.authorize(CommandId::kCalFactory, now).ok());
  EXPECT_TRUE(
      policy_.authorize(CommandId::kCalFactory, now + AccessPolicy::kUnlockValidityNs - 1).ok());
  EXPECT_FALSE(
      policy_.authorize(CommandId::kCalFactory, now + AccessPolicy::kUnlockValidityNs).ok());
  ASSERT_TRUE(policy_.unlock("open-sesame", now).ok());
  policy_.lock();
  EXPECT_FALSE(policy_.authorize(CommandId::kCalFactory, now).ok());
}

TEST_F(AccessPolicyTest, FailedUnlocksWaitLongerEachTime) {
  std::int64_t now = 1000 * kSecond;
  std::int64_t expected_ns = AccessPolicy::kFirstLockoutNs;
  for (int attempt = 1; attempt <= 12; ++attempt) {
    auto result = policy_.unlock("wrong-code", now);
    ASSERT_FALSE(result.ok());
    EXPECT_EQ(result.error(), NakCode::kBadCode);
    EXPECT_EQ(policy_.lockout_remaining_ns(now), expected_ns) << "attempt " << attempt;
    // During the lockout even the right code is refused without being checked.
    result = policy_.unlock("open-sesame", now + expected_ns - 1);
    ASSERT_FALSE(result.ok());
    EXPECT_EQ(result.error(), NakCode::kRateLimited);
    EXPECT_EQ(policy_.failed_attempts(), static_cast<std::uint32_t>(attempt));
    now += expected_ns;
    expected_ns = std::min(expected_ns * 2, AccessPolicy::kMaxLockoutNs);
  }
  EXPECT_EQ(policy_.lockout_remaining_ns(now), 0);
  ASSERT_TRUE(policy_.unlock("open-sesame", now).ok());
  EXPECT_EQ(policy_.failed_attempts(), 0u);
  ASSERT_FALSE(policy_.unlock("wrong-code", now).ok());
  EXPECT_EQ(policy_.lockout_remaining_ns(now), AccessPolicy::kFirstLockoutNs);
}

TEST_F(AccessPolicyTest, FailedUnlockEndsAnUnlock) {
  const std::int64_t now = 10 * kSecond;
  ASSERT_TRUE(policy_.unlock("open-sesame", now).ok());
  ASSERT_FALSE(policy_.unlock("wrong-code", now).ok());
  EXPECT_FALSE(policy_.unlocked(now));
}

TEST(AccessPolicyNoKeyTest, UnlockWithoutAStoredKeyIsRefused) {
  AccessPolicy policy;
  const auto result = policy.unlock("anything", 0);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error(), NakCode::kNoMaintenanceCode);
  EXPECT_EQ(policy.failed_attempts(), 0u);
}

}  // namespace
}  // namespace zenith::firmware::protocol
