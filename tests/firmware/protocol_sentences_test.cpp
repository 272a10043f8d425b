// Input sentences: ZDA, RMC, GGA, PASHR and PRDID, their fields, units, signs and ranges.
#include <gtest/gtest.h>

#include <string>

#include "firmware/protocol/input_sentences.h"
#include "tests/firmware/protocol_test_util.h"

namespace zenith::firmware::protocol {
namespace {

using testing::with_checksum;

Sentence parsed(const std::string& line) {
  auto sentence = parse_sentence(line);
  EXPECT_TRUE(sentence.ok()) << line;
  return sentence.ok() ? *sentence : Sentence{};
}

template <typename Parser>
SentenceError error_of(Parser parser, std::string_view body) {
  const auto result = parser(parsed(with_checksum(body)));
  EXPECT_FALSE(result.ok()) << body;
  return result.ok() ? SentenceError{} : result.error();
}

TEST(ZdaTest, ParsesTimeAndDate) {
  const auto zda = parse_zda(parsed("$GPZDA,201530.00,04,07,2002,00,00*60"));
  ASSERT_TRUE(zda.ok());
  EXPECT_EQ(zda->utc_time.hour, 20);
  EXPECT_EQ(zda->utc_time.minute, 15);
  EXPECT_DOUBLE_EQ(zda->utc_time.second, 30.0);
  EXPECT_DOUBLE_EQ(zda->utc_time.seconds_of_day(), 20 * 3600 + 15 * 60 + 30);
  EXPECT_EQ(zda->utc_date.year, 2002);
  EXPECT_EQ(zda->utc_date.month, 7);
  EXPECT_EQ(zda->utc_date.day, 4);
}

TEST(ZdaTest, AcceptsAnyTalkerAndEmptyZone) {
  const auto zda = parse_zda(parsed(with_checksum("INZDA,235959.9999,29,02,2024,,")));
  ASSERT_TRUE(zda.ok());
  EXPECT_DOUBLE_EQ(zda->utc_time.second, 59.9999);
  EXPECT_EQ(zda->utc_date.day, 29);
}

TEST(ZdaTest, RejectsBadDatesTimesAndCounts) {
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.00,29,02,2023,00,00"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.00,31,04,2023,00,00"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.00,01,13,2023,00,00"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,241530.00,01,01,2023,00,00"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,206030.00,01,01,2023,00,00"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,2015,01,01,2023,00,00"), SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.,01,01,2023,00,00"), SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.00,1,01,2023,00,00"), SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.00,01,01,23,00,00"), SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,,01,01,2023,00,00"), SentenceError::kMissingField);
  EXPECT_EQ(error_of(parse_zda, "GPZDA,201530.00,01,01,2023"), SentenceError::kWrongFieldCount);
  EXPECT_EQ(error_of(parse_zda, "GPRMC,201530.00,01,01,2023,00,00"), SentenceError::kWrongType);
}

TEST(RmcTest, ParsesPositionWithHemispheres) {
  const auto rmc =
      parse_rmc(parsed("$GPRMC,081836,A,3751.65,S,14507.36,E,000.0,360.0,130998,011.3,E*62"));
  ASSERT_TRUE(rmc.ok());
  EXPECT_TRUE(rmc->valid);
  ASSERT_TRUE(rmc->position.has_value());
  EXPECT_NEAR(rmc->position->latitude_deg, -(37 + 51.65 / 60), 1e-12);
  EXPECT_NEAR(rmc->position->longitude_deg, 145 + 7.36 / 60, 1e-12);
  EXPECT_EQ(rmc->utc_date.year, 1998);
  EXPECT_EQ(rmc->utc_date.month, 9);
  EXPECT_EQ(rmc->utc_date.day, 13);
  EXPECT_EQ(rmc->utc_time.hour, 8);
}

TEST(RmcTest, AcceptsModeFieldAndWarningWithoutPosition) {
  const auto with_mode = parse_rmc(parsed(
      with_checksum("GNRMC,123519.50,A,4807.038,N,01131.000,W,022.4,084.4,230326,003.1,W,A")));
  ASSERT_TRUE(with_mode.ok());
  EXPECT_NEAR(with_mode->position->longitude_deg, -(11 + 31.0 / 60), 1e-12);
  EXPECT_EQ(with_mode->utc_date.year, 2026);
  const auto warning = parse_rmc(parsed(with_checksum("GPRMC,123519,V,,,,,,,230326,,")));
  ASSERT_TRUE(warning.ok());
  EXPECT_FALSE(warning->valid);
  EXPECT_FALSE(warning->position.has_value());
}

TEST(RmcTest, RejectsBadPositionsAndFlags) {
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,X,3751.65,S,14507.36,E,0,0,130998,,"),
            SentenceError::kBadFlag);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,3751.65,Q,14507.36,E,0,0,130998,,"),
            SentenceError::kBadFlag);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,3760.00,S,14507.36,E,0,0,130998,,"),
            SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,9130.00,S,14507.36,E,0,0,130998,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,3751.65,S,18107.36,E,0,0,130998,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,351.65,S,14507.36,E,0,0,130998,,"),
            SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,,,,,0,0,130998,,"), SentenceError::kMissingField);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,3751.65,S,14507.36,E,0,0,320998,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_rmc, "GPRMC,081836,A,3751.65,S"), SentenceError::kWrongFieldCount);
}

TEST(GgaTest, ParsesPositionQualityAndEllipsoidalHeight) {
  const auto gga =
      parse_gga(parsed("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"));
  ASSERT_TRUE(gga.ok());
  EXPECT_EQ(gga->fix_quality, 1);
  EXPECT_EQ(gga->satellites, 8);
  ASSERT_TRUE(gga->position.has_value());
  EXPECT_NEAR(gga->position->latitude_deg, 48 + 7.038 / 60, 1e-12);
  EXPECT_NEAR(gga->position->longitude_deg, 11 + 31.0 / 60, 1e-12);
  EXPECT_DOUBLE_EQ(gga->altitude_msl_m, 545.4);
  EXPECT_DOUBLE_EQ(*gga->geoid_separation_m, 46.9);
  EXPECT_DOUBLE_EQ(gga->ellipsoidal_height_m(), 545.4 + 46.9);
}

TEST(GgaTest, NoFixNeedsNoPosition) {
  const auto gga = parse_gga(parsed("$GPGGA,000000,,,,,0,00,,,,,,,*66"));
  ASSERT_TRUE(gga.ok());
  EXPECT_EQ(gga->fix_quality, 0);
  EXPECT_FALSE(gga->position.has_value());
}

TEST(GgaTest, RejectsMissingOrBadValues) {
  EXPECT_EQ(error_of(parse_gga, "GPGGA,123519,,,,,1,08,0.9,545.4,M,46.9,M,,"),
            SentenceError::kMissingField);
  EXPECT_EQ(error_of(parse_gga, "GPGGA,123519,4807.038,N,01131.000,E,9,08,0.9,545.4,M,46.9,M,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_gga, "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,F,46.9,M,,"),
            SentenceError::kBadFlag);
  EXPECT_EQ(error_of(parse_gga, "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,,M,46.9,M,,"),
            SentenceError::kMissingField);
  EXPECT_EQ(error_of(parse_gga, "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,5e2,M,46.9,M,,"),
            SentenceError::kBadFormat);
  EXPECT_EQ(error_of(parse_gga, "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9"),
            SentenceError::kWrongFieldCount);
}

TEST(PashrTest, ParsesAttitudeAccuraciesAndFlags) {
  const auto pashr =
      parse_pashr(parsed("$PASHR,163029.000,158.09,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1*3B"));
  ASSERT_TRUE(pashr.ok());
  EXPECT_DOUBLE_EQ(pashr->heading_deg, 158.09);
  EXPECT_DOUBLE_EQ(pashr->roll_deg, -0.30);
  EXPECT_DOUBLE_EQ(pashr->pitch_deg, 0.31);
  EXPECT_DOUBLE_EQ(*pashr->heave_m, 0.01);
  EXPECT_DOUBLE_EQ(*pashr->sigma_roll_deg, 0.029);
  EXPECT_DOUBLE_EQ(*pashr->sigma_pitch_deg, 0.029);
  EXPECT_DOUBLE_EQ(*pashr->sigma_heading_deg, 0.059);
  EXPECT_EQ(*pashr->gnss_quality, 1);
  EXPECT_EQ(*pashr->ins_status, 1);
  EXPECT_EQ(pashr->utc_time.hour, 16);
}

TEST(PashrTest, AcceptsTheOlderTenFieldFormAndEmptyOptionals) {
  const auto pashr =
      parse_pashr(parsed(with_checksum("PASHR,163029.000,359.99,T,12.5,-3.25,,,,,")));
  ASSERT_TRUE(pashr.ok());
  EXPECT_FALSE(pashr->heave_m.has_value());
  EXPECT_FALSE(pashr->sigma_heading_deg.has_value());
  EXPECT_FALSE(pashr->gnss_quality.has_value());
  EXPECT_FALSE(pashr->ins_status.has_value());
}

TEST(PashrTest, RejectsOutOfRangeAndBadFlags) {
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,360.5,T,0,0,,,,,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,10,M,0,0,,,,,,"), SentenceError::kBadFlag);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,10,T,0,90.5,,,,,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,10,T,-180.1,0,,,,,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,10,T,0,0,,-0.1,,,,"),
            SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,10,T,0,0,,,,,7,"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,,T,0,0,,,,,,"), SentenceError::kMissingField);
  EXPECT_EQ(error_of(parse_pashr, "PASHR,163029.000,10,T,0,0"), SentenceError::kWrongFieldCount);
}

TEST(PrdidTest, ParsesPitchRollHeading) {
  const auto prdid = parse_prdid(parsed("$PRDID,-1.25,0.50,271.30*50"));
  ASSERT_TRUE(prdid.ok());
  EXPECT_DOUBLE_EQ(prdid->pitch_deg, -1.25);
  EXPECT_DOUBLE_EQ(prdid->roll_deg, 0.50);
  EXPECT_DOUBLE_EQ(prdid->heading_deg, 271.30);
  EXPECT_EQ(error_of(parse_prdid, "PRDID,-91,0,0"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_prdid, "PRDID,0,0,-1"), SentenceError::kOutOfRange);
  EXPECT_EQ(error_of(parse_prdid, "PRDID,0,0"), SentenceError::kWrongFieldCount);
  EXPECT_EQ(error_of(parse_prdid, "PRDID,0,x,0"), SentenceError::kBadFormat);
}

TEST(HeadingTest, ThreeSixtyWrapsToZero) {
  EXPECT_EQ(*parse_heading_deg("360.0"), 0.0);
  EXPECT_EQ(*parse_heading_deg("0"), 0.0);
  EXPECT_FALSE(parse_heading_deg("360.01").ok());
}

}  // namespace
}  // namespace zenith::firmware::protocol
