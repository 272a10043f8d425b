// NMEA framing: line assembly from a byte stream, sentence verification and splitting, the
// sentence writer and the strict number parsers.
#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <string>

#include "firmware/protocol/nmea.h"
#include "tests/firmware/protocol_test_util.h"

namespace zenith::firmware::protocol {
namespace {

using testing::feed;
using testing::with_checksum;

TEST(NmeaChecksumTest, MatchesPublishedExamples) {
  // NovAtel's PASHR example and the classic RMC example, checksums as published.
  EXPECT_EQ(nmea_checksum("PASHR,163029.000,158.09,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1"),
            0x3B);
  EXPECT_EQ(nmea_checksum("GPRMC,081836,A,3751.65,S,14507.36,E,000.0,360.0,130998,011.3,E"), 0x62);
}

TEST(ParseSentenceTest, SplitsAddressAndFields) {
  const auto sentence = parse_sentence("$GPZDA,201530.00,04,07,2002,00,00*60");
  ASSERT_TRUE(sentence.ok());
  EXPECT_EQ(sentence->address, "GPZDA");
  EXPECT_EQ(sentence->type, SentenceType::kZda);
  ASSERT_EQ(sentence->fields.size(), 6u);
  EXPECT_EQ(sentence->fields[0], "201530.00");
  EXPECT_EQ(sentence->fields[3], "2002");
}

TEST(ParseSentenceTest, KeepsEmptyFieldsAndAcceptsCrLf) {
  const auto sentence = parse_sentence("$GPGGA,000000,,,,,0,00,,,,,,,*66\r\n");
  ASSERT_TRUE(sentence.ok());
  ASSERT_EQ(sentence->fields.size(), 14u);
  EXPECT_TRUE(sentence->fields[1].empty());
  EXPECT_TRUE(sentence->fields[13].empty());
}

TEST(ParseSentenceTest, AcceptsLowerCaseChecksumDigits) {
  EXPECT_TRUE(
      parse_sentence("$PASHR,163029.000,158.09,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1*3b").ok());
}

TEST(ParseSentenceTest, RejectsWhatIsNotAVerifiedSentence) {
  const std::pair<std::string, NmeaError> cases[] = {
      {"GPZDA,201530.00,04,07,2002,00,00*60", NmeaError::kNoStart},
      {"$GPZDA,201530.00,04,07,2002,00,00", NmeaError::kNoChecksum},
      {"$GPZDA,201530.00,04,07,2002,00,00*6", NmeaError::kNoChecksum},
      {"$GPZDA,201530.00,04,07,2002,00,00*6G", NmeaError::kBadChecksumDigits},
      {"$GPZDA,201530.00,04,07,2002,00,00*61", NmeaError::kChecksumMismatch},
      {"$GPZDA,201530.00,04,07,2002,00,01*60", NmeaError::kChecksumMismatch},
      {with_checksum("GPZDA,20$530.00"), NmeaError::kBadCharacter},
      {with_checksum("GPZDA,20*530.00"), NmeaError::kBadCharacter},
      {with_checksum("GPZDA,2\x01"
                     "0"),
       NmeaError::kBadCharacter},
      {with_checksum(",1,2"), NmeaError::kBadAddress},
      {with_checksum("gpzda,1,2"), NmeaError::kBadAddress},
      {with_checksum("PZEN," + std::string(80, 'A')), NmeaError::kTooLong},
      {"", NmeaError::kNoStart},
      {"$*00", NmeaError::kBadAddress},
  };
  for (const auto& [line, error] : cases) {
    const auto sentence = parse_sentence(line);
    ASSERT_FALSE(sentence.ok()) << line;
    EXPECT_EQ(sentence.error(), error) << line << ": " << to_string(sentence.error());
  }
}

TEST(ParseSentenceTest, LengthLimitIsEightyTwoWithCrLf) {
  // 80 characters from '$' to the checksum: allowed; 81: refused.
  const std::string fits = with_checksum("PZEN," + std::string(80 - 9, 'A'));
  ASSERT_EQ(fits.size(), 80u);
  EXPECT_TRUE(parse_sentence(fits).ok());
  EXPECT_TRUE(parse_sentence(fits + "\r\n").ok());
  const std::string too_long = with_checksum("PZEN," + std::string(80 - 8, 'A'));
  const auto parsed = parse_sentence(too_long);
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.error(), NmeaError::kTooLong);
}

TEST(SentenceTypeTest, IgnoresTheTalkerId) {
  EXPECT_EQ(sentence_type("GPZDA"), SentenceType::kZda);
  EXPECT_EQ(sentence_type("INZDA"), SentenceType::kZda);
  EXPECT_EQ(sentence_type("GNRMC"), SentenceType::kRmc);
  EXPECT_EQ(sentence_type("GLGGA"), SentenceType::kGga);
  EXPECT_EQ(sentence_type("PASHR"), SentenceType::kPashr);
  EXPECT_EQ(sentence_type("PRDID"), SentenceType::kPrdid);
  EXPECT_EQ(sentence_type("PZEN"), SentenceType::kPzen);
  EXPECT_EQ(sentence_type("GPGSV"), SentenceType::kUnknown);
  EXPECT_EQ(sentence_type("PXZDA"), SentenceType::kUnknown);
  EXPECT_EQ(sentence_type("ZDA"), SentenceType::kUnknown);
}

TEST(LineAssemblerTest, HandsOutLinesEndedByCrLfOrEitherAlone) {
  LineAssembler assembler;
  const auto lines = feed(assembler, "$A*00\r\n$B*00\n$C*00\r");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "$A*00");
  EXPECT_EQ(lines[1], "$B*00");
  EXPECT_EQ(lines[2], "$C*00");
  EXPECT_EQ(assembler.stats().lines, 3u);
  EXPECT_EQ(assembler.stats().junk_bytes, 0u);
}

TEST(LineAssemblerTest, SkipsJunkAndRestartsAtDollar) {
  LineAssembler assembler;
  const auto lines = feed(assembler, "noise\xff$PARTIAL$GOOD*00\r\n");
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "$GOOD*00");
  EXPECT_EQ(assembler.stats().junk_bytes, 6u);
  EXPECT_EQ(assembler.stats().cut_lines, 1u);
}

TEST(LineAssemblerTest, DropsAndCountsOverlongLines) {
  LineAssembler assembler;
  const std::string overlong = "$" + std::string(kMaxLineChars, 'A') + "\r\n";
  const std::string longest = "$" + std::string(kMaxLineChars - 1, 'B') + "\r\n";
  const auto lines = feed(assembler, overlong + longest + "$X*00\r\n");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].size(), kMaxLineChars);
  EXPECT_EQ(lines[1], "$X*00");
  EXPECT_EQ(assembler.stats().overlong_lines, 1u);
}

TEST(LineAssemblerTest, DropsAndCountsLinesWithBinaryBytes) {
  LineAssembler assembler;
  std::string bytes = "$AB";
  bytes += '\0';
  bytes += "CD*00\r\n$OK*00\r\n";
  const auto lines = feed(assembler, bytes);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0], "$OK*00");
  EXPECT_EQ(assembler.stats().binary_lines, 1u);
}

TEST(SentenceWriterTest, BuildsSentenceWithChecksumAndCrLf) {
  std::array<char, kMaxSentenceChars> buffer;
  SentenceWriter writer(buffer);
  writer.begin("PASHR");
  writer.add("163029.000");
  writer.add_fixed(158.09, 2);
  writer.add("T");
  writer.add_fixed(-0.30, 2, true);
  writer.add_fixed(0.31, 2, true);
  writer.add_fixed(0.01, 2, true);
  writer.add_fixed(0.029, 3);
  writer.add_fixed(0.029, 3);
  writer.add_fixed(0.059, 3);
  writer.add_unsigned(1);
  writer.add_signed(1);
  const auto sentence = writer.finish();
  ASSERT_TRUE(sentence.ok());
  EXPECT_EQ(*sentence, "$PASHR,163029.000,158.09,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1*3B\r\n");
}

TEST(SentenceWriterTest, WritesNegativeZeroWithoutSign) {
  std::array<char, kMaxSentenceChars> buffer;
  SentenceWriter writer(buffer);
  writer.begin("PZEN");
  writer.add_fixed(-0.00001, 3);
  writer.add_fixed(-0.00001, 3, true);
  writer.add_fixed(-2.5, 1);
  const auto sentence = writer.finish();
  ASSERT_TRUE(sentence.ok());
  EXPECT_EQ(sentence->substr(0, 23), "$PZEN,0.000,+0.000,-2.5");
}

TEST(SentenceWriterTest, WritesTimeOfDay) {
  std::array<char, kMaxSentenceChars> buffer;
  SentenceWriter writer(buffer);
  writer.begin("PZEN");
  writer.add_time_of_day(11 * 3600 + 53 * 60 + 39.3434);
  writer.add_time_of_day(86399.9999);  // rounds up but stays in the day
  const auto sentence = writer.finish();
  ASSERT_TRUE(sentence.ok());
  EXPECT_EQ(sentence->substr(0, 27), "$PZEN,115339.343,235959.999");
}

TEST(SentenceWriterTest, RefusesOverlongSentences) {
  std::array<char, 200> buffer;
  SentenceWriter writer(buffer);
  writer.begin("PZEN");
  writer.add(std::string(kMaxSentenceChars - 10, 'A'));  // 5 + 73 + 5 = 83 characters
  const auto sentence = writer.finish();
  ASSERT_FALSE(sentence.ok());
  EXPECT_EQ(sentence.error(), NmeaError::kTooLong);
  writer.begin("PZEN");
  writer.add(std::string(kMaxSentenceChars - 11, 'A'));  // exactly 82
  const auto fits = writer.finish();
  ASSERT_TRUE(fits.ok());
  EXPECT_EQ(fits->size(), kMaxSentenceChars);
}

TEST(SentenceWriterTest, RefusesReservedCharactersAndNonFiniteValues) {
  std::array<char, kMaxSentenceChars> buffer;
  for (const char* text : {"a,b", "a*b", "$", "!", "~", "\\", "^"}) {
    SentenceWriter writer(buffer);
    writer.begin("PZEN");
    writer.add(text);
    const auto sentence = writer.finish();
    ASSERT_FALSE(sentence.ok()) << text;
    EXPECT_EQ(sentence.error(), NmeaError::kBadValue);
  }
  SentenceWriter writer(buffer);
  writer.begin("PZEN");
  writer.add_fixed(std::numeric_limits<double>::quiet_NaN(), 2);
  ASSERT_FALSE(writer.finish().ok());
}

TEST(SentenceWriterTest, ReportsASmallBuffer) {
  std::array<char, 10> buffer;
  SentenceWriter writer(buffer);
  writer.begin("PZEN");
  writer.add("ACK");
  const auto sentence = writer.finish();
  ASSERT_FALSE(sentence.ok());
  EXPECT_EQ(sentence.error(), NmeaError::kBufferTooSmall);
}

TEST(ParseNumberTest, AcceptsOnlyPlainDecimals) {
  EXPECT_EQ(parse_decimal("12.5"), 12.5);
  EXPECT_EQ(parse_decimal("+0.31"), 0.31);
  EXPECT_EQ(parse_decimal("-0.30"), -0.30);
  EXPECT_EQ(parse_decimal("7"), 7.0);
  EXPECT_EQ(parse_decimal(".5"), 0.5);
  for (const char* bad :
       {"", "+", "-", ".", "1e3", "inf", "nan", "0x10", " 1", "1 ", "1.2.3", "--1", "+-1"}) {
    EXPECT_FALSE(parse_decimal(bad).has_value()) << bad;
  }
  EXPECT_EQ(parse_unsigned("42"), 42u);
  EXPECT_EQ(parse_unsigned("4294967295"), 4294967295u);
  for (const char* bad : {"", "-1", "+1", "4294967296", "1.0", "x"}) {
    EXPECT_FALSE(parse_unsigned(bad).has_value()) << bad;
  }
}

}  // namespace
}  // namespace zenith::firmware::protocol
