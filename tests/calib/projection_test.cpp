#include "calib/projection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "calib/frames.h"

namespace zenith::calib {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// ned <- equatorial of date for local sidereal angle `lst` and latitude `phi`: the zenith is
// (RA, Dec) = (lst, phi); north in ned is the meridian toward the pole.
Eigen::Vector3d ned_from_radec(double ra_rad, double dec_rad, double lst_rad, double phi_rad) {
  const double ha = lst_rad - ra_rad;
  // Local equatorial (x to the meridian's equator point, y to the west, z to the pole): the
  // hour angle grows westward.
  const Eigen::Vector3d local(std::cos(dec_rad) * std::cos(ha), std::cos(dec_rad) * std::sin(ha),
                              std::sin(dec_rad));
  // Rotate so that the zenith (phi on the meridian) becomes up.
  const double sp = std::sin(phi_rad), cp = std::cos(phi_rad);
  const double north = -sp * local.x() + cp * local.z();
  const double up = cp * local.x() + sp * local.z();
  const double east = -local.y();
  return {north, east, -up};
}

TEST(Optics, SeedSensorFocalLengthInPixels) {
  const Optics optics;
  EXPECT_NEAR(optics.focal_length_x_px(), 160.0 / (6.4672 / 768.0), 1e-9);
  EXPECT_NEAR(optics.focal_length_x_px(), 19000.49, 0.01);
  EXPECT_NEAR(optics.focal_length_y_px(), 19078.37, 0.01);
  // One pixel is about 10.9 arcsec, as the seed says.
  EXPECT_NEAR(206264.806 / optics.focal_length_x_px(), 10.86, 0.01);
}

TEST(Optics, CentredCoordinatesFollowFramesMd) {
  const Optics optics;
  const Eigen::Vector2d first = optics.centred_from_pixel({0.0, 0.0});
  EXPECT_DOUBLE_EQ(first.x(), -383.5);
  EXPECT_DOUBLE_EQ(first.y(), -287.5);
  const Eigen::Vector2d back = optics.pixel_from_centred(first);
  EXPECT_DOUBLE_EQ(back.x(), 0.0);
  EXPECT_DOUBLE_EQ(back.y(), 0.0);
  EXPECT_DOUBLE_EQ(optics.corners_centred_px()(0, 3), 383.5);
  EXPECT_DOUBLE_EQ(optics.corners_centred_px()(1, 3), 287.5);
}

TEST(Projection, ZenithProjectsToTheCentre) {
  const auto r = reference_from_ned({0.0, 0.0, -1.0}, Eigen::Matrix3d::Identity(), Optics{});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->norm(), 0.0, 1e-12);
}

TEST(Projection, NorthIsPlusXAndEastIsMinusYForALevelBase) {
  const Optics optics;
  const double zd = 0.5 * kDeg;
  const auto north =
      reference_from_ned({std::sin(zd), 0.0, -std::cos(zd)}, Eigen::Matrix3d::Identity(), optics);
  const auto east =
      reference_from_ned({0.0, std::sin(zd), -std::cos(zd)}, Eigen::Matrix3d::Identity(), optics);
  ASSERT_TRUE(north.ok() && east.ok());
  EXPECT_NEAR(north->x(), optics.focal_length_x_px() * std::tan(zd), 1e-9);
  EXPECT_NEAR(north->y(), 0.0, 1e-12);
  EXPECT_NEAR(east->x(), 0.0, 1e-12);
  EXPECT_NEAR(east->y(), -optics.focal_length_y_px() * std::tan(zd), 1e-9);
}

TEST(Projection, BelowTheTangentPlaneIsAnError) {
  const auto r = reference_from_ned({1.0, 0.0, 0.0}, Eigen::Matrix3d::Identity(), Optics{});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), CalibError::kBelowHorizon);
  const auto nan =
      reference_from_ned({std::nan(""), 0.0, -1.0}, Eigen::Matrix3d::Identity(), Optics{});
  ASSERT_FALSE(nan.ok());
  EXPECT_EQ(nan.error(), CalibError::kNonFiniteInput);
}

TEST(Projection, BaseFromReferenceInvertsTheProjection) {
  const Optics optics;
  const Eigen::Vector2d reference(-250.25, 199.75);
  const auto back = reference_from_base(base_from_reference(reference, optics), optics);
  ASSERT_TRUE(back.ok());
  EXPECT_NEAR((*back - reference).norm(), 0.0, 1e-9);
}

TEST(Projection, SeedZenithFormAgreesWithTheNedFormForALevelBase) {
  // The seed's zenith (alpha0, delta0) = (local sidereal angle, latitude) and stars spread over
  // the field: eq. 3 and the frames.md projection give the same (x', y') to 1e-9 px.
  const Optics optics;
  const double lst = 22.616 * kDeg;
  const double phi = (38.0 + 31.0 / 60.0 + 20.0 / 3600.0) * kDeg;
  for (int k = 0; k < 25; ++k) {
    const double ra = lst + (-1.4 + 0.117 * k) * kDeg;
    const double dec = phi + (0.8 - 0.067 * k) * kDeg;
    const auto seed = zenith_reference(ra, dec, lst, phi, optics);
    const auto ned =
        reference_from_ned(ned_from_radec(ra, dec, lst, phi), Eigen::Matrix3d::Identity(), optics);
    ASSERT_TRUE(seed.ok() && ned.ok());
    EXPECT_NEAR(seed->x(), ned->x(), 1e-9) << k;
    EXPECT_NEAR(seed->y(), ned->y(), 1e-9) << k;
  }
}

TEST(Projection, TiltedBaseProjectsAboutItsNormal) {
  // The base normal of a tilted base images at the centre; the zenith does not.
  const Eigen::Matrix3d r = r_base_from_ned({37.0 * kDeg, 2.0 * kDeg, -1.5 * kDeg});
  const Eigen::Vector3d up_base_in_ned = r.transpose() * Eigen::Vector3d(0.0, 0.0, -1.0);
  const auto normal = reference_from_ned(up_base_in_ned, r, Optics{});
  const auto zenith = reference_from_ned({0.0, 0.0, -1.0}, r, Optics{});
  ASSERT_TRUE(normal.ok() && zenith.ok());
  EXPECT_NEAR(normal->norm(), 0.0, 1e-9);
  EXPECT_GT(zenith->norm(), 500.0);
}

}  // namespace
}  // namespace zenith::calib
