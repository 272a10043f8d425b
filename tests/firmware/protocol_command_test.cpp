// $PZEN commands: parsing into typed commands, the Settings they change, and the NAK codes.
#include <gtest/gtest.h>

#include <string>

#include "firmware/protocol/command.h"
#include "tests/firmware/protocol_test_util.h"

namespace zenith::firmware::protocol {
namespace {

using testing::with_checksum;

Result<Command, NakCode> command_of(std::string_view body) {
  const std::string text = with_checksum(body);
  const auto sentence = parse_sentence(text);
  EXPECT_TRUE(sentence.ok()) << body;
  if (!sentence) return NakCode::kInternal;
  return parse_command(*sentence);
}

NakCode nak_of(std::string_view body) {
  const auto command = command_of(body);
  EXPECT_FALSE(command.ok()) << body;
  return command.ok() ? NakCode::kInternal : command.error();
}

TEST(CommandTest, ParsesUnlockAndCopiesTheCode) {
  const auto command = command_of("PZEN,UNLOCK,s3cret-Code");
  ASSERT_TRUE(command.ok());
  EXPECT_EQ(command->id, CommandId::kUnlock);
  EXPECT_EQ(command->unlock_code(), "s3cret-Code");
}

TEST(CommandTest, ParsesCalibrationRequests) {
  const auto factory = command_of("PZEN,CAL,FACTORY,14,20,5.5");
  ASSERT_TRUE(factory.ok());
  EXPECT_EQ(factory->id, CommandId::kCalFactory);
  EXPECT_EQ(factory->calibration.model, CalibrationModel::kFourteenParameter);
  EXPECT_EQ(factory->calibration.frames, 20u);
  EXPECT_DOUBLE_EQ(factory->calibration.spacing_s, 5.5);
  const auto self = command_of("PZEN,CAL,SELF,6,1,0");
  ASSERT_TRUE(self.ok());
  EXPECT_EQ(self->id, CommandId::kCalSelf);
  EXPECT_EQ(self->calibration.model, CalibrationModel::kSixParameter);
}

TEST(CommandTest, ParsesCommandsWithoutArguments) {
  const std::pair<const char*, CommandId> cases[] = {
      {"PZEN,CAL,STATUS", CommandId::kCalStatus}, {"PZEN,CAL,ABORT", CommandId::kCalAbort},
      {"PZEN,CAL,GET", CommandId::kCalGet},       {"PZEN,CAL,RESTORE", CommandId::kCalRestore},
      {"PZEN,GET,BASE", CommandId::kGetBase},     {"PZEN,GET,WEATHER", CommandId::kGetWeather},
      {"PZEN,GET,SITE", CommandId::kGetSite},     {"PZEN,GET,DUT1", CommandId::kGetDut1},
      {"PZEN,GET,TIME", CommandId::kGetTime},     {"PZEN,GET,OPTICS", CommandId::kGetOptics},
      {"PZEN,GET,RATE", CommandId::kGetRate},     {"PZEN,GET,OUTPUT", CommandId::kGetOutput},
  };
  for (const auto& [body, id] : cases) {
    const auto command = command_of(body);
    ASSERT_TRUE(command.ok()) << body;
    EXPECT_EQ(command->id, id) << body;
  }
}

TEST(CommandTest, SetCommandsChangeOnlyTheirSetting) {
  Settings settings;
  const Settings defaults;
  auto command = command_of("PZEN,SET,WEATHER,1013.25,15.5,0.40");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_DOUBLE_EQ(settings.weather.pressure_hpa, 1013.25);
  EXPECT_DOUBLE_EQ(settings.weather.temperature_c, 15.5);
  EXPECT_DOUBLE_EQ(settings.weather.relative_humidity, 0.40);
  EXPECT_EQ(settings.dut1_s, defaults.dut1_s);
  EXPECT_DOUBLE_EQ(settings.site.height_m, defaults.site.height_m);

  command = command_of("PZEN,SET,BASE,90,-1.5,2.25");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_DOUBLE_EQ(settings.base.heading_deg, 90.0);
  EXPECT_DOUBLE_EQ(settings.base.pitch_deg, -1.5);
  EXPECT_DOUBLE_EQ(settings.base.roll_deg, 2.25);
  EXPECT_DOUBLE_EQ(settings.weather.pressure_hpa, 1013.25);

  command = command_of("PZEN,SET,SITE,-33.8568,151.2153,58.3");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_DOUBLE_EQ(settings.site.latitude_deg, -33.8568);
  EXPECT_DOUBLE_EQ(settings.site.longitude_deg, 151.2153);
  EXPECT_DOUBLE_EQ(settings.site.height_m, 58.3);

  command = command_of("PZEN,SET,DUT1,-0.1234");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_EQ(settings.dut1_s, -0.1234);

  // SET,TIME: both values; empty fields back to the defaults.
  command = command_of("PZEN,SET,TIME,38,0.4");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_EQ(settings.tai_minus_utc_s, 38.0);
  EXPECT_EQ(settings.dut1_s, 0.4);
  command = command_of("PZEN,SET,TIME,,");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_FALSE(settings.tai_minus_utc_s.has_value());
  EXPECT_FALSE(settings.dut1_s.has_value());

  command = command_of("PZEN,SET,OPTICS,160.5,8.4,8.39");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_DOUBLE_EQ(settings.optics.focal_length_mm, 160.5);
  EXPECT_DOUBLE_EQ(settings.optics.pixel_pitch_y_um, 8.39);

  command = command_of("PZEN,SET,RATE,5");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_DOUBLE_EQ(settings.rate_hz, 5.0);

  command = command_of("PZEN,SET,OUTPUT,ATT,THS,PASHR");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_EQ(settings.output, (OutputSelection{true, false, true, true}));
  command = command_of("PZEN,SET,OUTPUT,NONE");
  ASSERT_TRUE(command.ok());
  EXPECT_TRUE(apply_setting(*command, settings));
  EXPECT_EQ(settings.output, (OutputSelection{false, false, false, false}));

  command = command_of("PZEN,CAL,STATUS");
  ASSERT_TRUE(command.ok());
  const Settings before = settings;
  EXPECT_FALSE(apply_setting(*command, settings));
  EXPECT_EQ(settings.output, before.output);
  EXPECT_DOUBLE_EQ(settings.rate_hz, before.rate_hz);
}

TEST(CommandTest, PressureZeroTurnsRefractionOff) {
  const auto command = command_of("PZEN,SET,WEATHER,0,20,0.5");
  ASSERT_TRUE(command.ok());
  EXPECT_DOUBLE_EQ(command->settings.weather.pressure_hpa, 0.0);
}

TEST(CommandTest, NaksEachKindOfBadCommand) {
  const std::pair<const char*, NakCode> cases[] = {
      {"PZEN,FOO", NakCode::kUnknownCommand},
      {"PZEN,CAL,NOW", NakCode::kUnknownCommand},
      {"PZEN", NakCode::kUnknownCommand},
      {"PZEN,UNLOCK", NakCode::kWrongFieldCount},
      {"PZEN,UNLOCK,abc", NakCode::kBadValue},
      {"PZEN,UNLOCK,123456789012345678901234567890123", NakCode::kBadValue},
      {"PZEN,CAL,FACTORY,14,20", NakCode::kWrongFieldCount},
      {"PZEN,CAL,FACTORY,14,20,5,1", NakCode::kWrongFieldCount},
      {"PZEN,CAL,FACTORY,8,20,5", NakCode::kOutOfRange},
      {"PZEN,CAL,FACTORY,14,0,5", NakCode::kOutOfRange},
      {"PZEN,CAL,FACTORY,14,257,5", NakCode::kOutOfRange},
      {"PZEN,CAL,FACTORY,14,20,-1", NakCode::kOutOfRange},
      {"PZEN,CAL,SELF,x,20,5", NakCode::kBadValue},
      {"PZEN,CAL,SELF,6,2.5,5", NakCode::kBadValue},
      {"PZEN,CAL,STATUS,1", NakCode::kWrongFieldCount},
      {"PZEN,SET,BASE,360.5,0,0", NakCode::kOutOfRange},
      {"PZEN,SET,BASE,0,91,0", NakCode::kOutOfRange},
      {"PZEN,SET,BASE,0,0,inf", NakCode::kBadValue},
      {"PZEN,SET,WEATHER,1013,20,1.5", NakCode::kOutOfRange},
      {"PZEN,SET,WEATHER,-1,20,0.5", NakCode::kOutOfRange},
      {"PZEN,SET,WEATHER,1013,20", NakCode::kWrongFieldCount},
      {"PZEN,SET,SITE,95,0,0", NakCode::kOutOfRange},
      {"PZEN,SET,SITE,0,0,", NakCode::kBadValue},
      {"PZEN,SET,DUT1,1.5", NakCode::kOutOfRange},
      {"PZEN,SET,TIME,37,1.5", NakCode::kOutOfRange},
      {"PZEN,SET,TIME,101,0", NakCode::kOutOfRange},
      {"PZEN,SET,TIME,37.5,0", NakCode::kBadValue},
      {"PZEN,SET,TIME,37", NakCode::kWrongFieldCount},
      {"PZEN,SET,OPTICS,0,8,8", NakCode::kOutOfRange},
      {"PZEN,SET,RATE,0", NakCode::kOutOfRange},
      {"PZEN,SET,RATE,51", NakCode::kOutOfRange},
      {"PZEN,SET,OUTPUT", NakCode::kWrongFieldCount},
      {"PZEN,SET,OUTPUT,ATT,GGA", NakCode::kBadValue},
      {"PZEN,SET,OUTPUT,ATT,HDT,THS,PASHR,ATT", NakCode::kWrongFieldCount},
      {"PZEN,GET,WEATHER,1", NakCode::kWrongFieldCount},
      {"PZEN,GET,NOTHING", NakCode::kUnknownCommand},
  };
  for (const auto& [body, code] : cases) {
    EXPECT_EQ(nak_of(body), code) << body << " gave " << to_string(nak_of(body));
  }
}

TEST(CommandTest, IdentifiesTheCommandOfAMalformedSentence) {
  const std::string text = with_checksum("PZEN,CAL,FACTORY,99");
  const auto sentence = parse_sentence(text);
  ASSERT_TRUE(sentence.ok());
  EXPECT_EQ(identify_command(*sentence), CommandId::kCalFactory);
  EXPECT_STREQ(command_name(identify_command(*sentence)), "CAL.FACTORY");
  const std::string other_text = with_checksum("GPZDA,CAL,FACTORY");
  const auto other = parse_sentence(other_text);
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(identify_command(*other), CommandId::kUnknown);
  EXPECT_STREQ(command_name(CommandId::kUnknown), "UNKNOWN");
}

TEST(CommandTest, RecognisesTheDevicesOwnOutput) {
  for (const char* body : {"PZEN,ACK,UNLOCK,600", "PZEN,NAK,UNKNOWN,1,unknown command",
                           "PZEN,ATT,115339.343,,,,,,,1,3,2", "PZEN,CAL,DONE,1,187,1.23,0.99",
                           "PZEN,CAL,PARAM,7,3,-1.25e-05"}) {
    const std::string text = with_checksum(body);
    const auto sentence = parse_sentence(text);
    ASSERT_TRUE(sentence.ok());
    EXPECT_TRUE(is_device_output(*sentence)) << body;
  }
  for (const char* body : {"PZEN,CAL,GET", "PZEN,CAL", "PZEN", "GPZDA,ACK"}) {
    const std::string text = with_checksum(body);
    const auto sentence = parse_sentence(text);
    ASSERT_TRUE(sentence.ok());
    EXPECT_FALSE(is_device_output(*sentence)) << body;
  }
}

TEST(CommandTest, SettingCommandsAreTheSetsAndGets) {
  EXPECT_TRUE(is_setting_command(CommandId::kSetRate));
  EXPECT_TRUE(is_setting_command(CommandId::kGetOutput));
  EXPECT_FALSE(is_setting_command(CommandId::kCalGet));
  EXPECT_FALSE(is_setting_command(CommandId::kUnlock));
}

}  // namespace
}  // namespace zenith::firmware::protocol
