#include "calib/frames.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "calib/crc32c.h"

namespace zenith::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Frames, LevelNorthIsIdentity) {
  EXPECT_TRUE(r_base_from_ned({}).isApprox(Eigen::Matrix3d::Identity(), 1e-15));
}

TEST(Frames, HeadingTurnsNorthTowardEast) {
  // Heading 90 deg: the base's forward axis points east, so east in ned is +x in base.
  const Eigen::Matrix3d r = r_base_from_ned({90.0 * kDeg, 0.0, 0.0});
  EXPECT_TRUE((r * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX(), 1e-15));
}

TEST(Frames, PitchUpRaisesTheNose) {
  // Nose up 10 deg: the forward axis x_base points 10 deg above the horizon.
  const Eigen::Matrix3d r = r_base_from_ned({0.0, 10.0 * kDeg, 0.0});
  const Eigen::Vector3d forward_in_ned = r.transpose() * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(forward_in_ned.z(), -std::sin(10.0 * kDeg), 1e-15);  // z down: negative is up
}

TEST(Frames, AttitudeRoundTrip) {
  const BaseAttitude in{37.0 * kDeg, 2.0 * kDeg, -1.5 * kDeg};
  const BaseAttitude out = base_attitude_from(r_base_from_ned(in));
  EXPECT_NEAR(out.heading_rad, in.heading_rad, 1e-14);
  EXPECT_NEAR(out.pitch_rad, in.pitch_rad, 1e-14);
  EXPECT_NEAR(out.roll_rad, in.roll_rad, 1e-14);
}

TEST(Frames, NominalCameraLooksUp) {
  const Eigen::Vector3d up_in_base(0.0, 0.0, -1.0);
  EXPECT_TRUE((r_cam_from_base_nominal() * up_in_base).isApprox(Eigen::Vector3d::UnitZ()));
}

TEST(Crc32c, KnownCheckValue) {
  // The standard check value of CRC-32C for "123456789" (RFC 3720, appendix B.4).
  const char text[] = "123456789";
  const auto bytes = std::as_bytes(std::span(text, 9));
  EXPECT_EQ(crc32c(bytes), 0xE3069283u);
  EXPECT_EQ(crc32c(bytes.subspan(4), crc32c(bytes.first(4))), 0xE3069283u);
}

}  // namespace
}  // namespace zenith::calib
