// Malformed input: bad checksums, overlong lines, binary bytes, wrong field counts and
// out-of-range values are NAKed (commands) or ignored (input sentences), and change nothing.
// The driver below reads lines the way the daemon does: assembler, sentence, typed parser.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/protocol/access_policy.h"
#include "firmware/protocol/command.h"
#include "firmware/protocol/input_sentences.h"
#include "tests/firmware/protocol_test_util.h"

namespace zenith::firmware::protocol {
namespace {

using testing::with_checksum;

bool same(const Settings& a, const Settings& b) {
  return a.base.heading_deg == b.base.heading_deg && a.base.pitch_deg == b.base.pitch_deg &&
         a.base.roll_deg == b.base.roll_deg && a.weather.pressure_hpa == b.weather.pressure_hpa &&
         a.weather.temperature_c == b.weather.temperature_c &&
         a.weather.relative_humidity == b.weather.relative_humidity &&
         a.site.latitude_deg == b.site.latitude_deg &&
         a.site.longitude_deg == b.site.longitude_deg && a.site.height_m == b.site.height_m &&
         a.dut1_s == b.dut1_s && a.optics.focal_length_mm == b.optics.focal_length_mm &&
         a.optics.pixel_pitch_x_um == b.optics.pixel_pitch_x_um &&
         a.optics.pixel_pitch_y_um == b.optics.pixel_pitch_y_um && a.rate_hz == b.rate_hz &&
         a.output == b.output;
}

// What the device took from its input.
struct Driver {
  LineAssembler assembler;
  Settings settings;
  AccessPolicy policy;
  std::uint32_t inputs_used = 0;     // input sentences accepted by their parser
  std::uint32_t commands_acked = 0;  // commands that would be ACKed
  std::vector<NakCode> naks;

  void line(std::string_view text) {
    const auto sentence = parse_sentence(text);
    if (!sentence) return;  // ignored: not a verified sentence
    switch (sentence->type) {
      case SentenceType::kZda:
        inputs_used += parse_zda(*sentence).ok() ? 1 : 0;
        return;
      case SentenceType::kRmc:
        inputs_used += parse_rmc(*sentence).ok() ? 1 : 0;
        return;
      case SentenceType::kGga:
        inputs_used += parse_gga(*sentence).ok() ? 1 : 0;
        return;
      case SentenceType::kPashr:
        inputs_used += parse_pashr(*sentence).ok() ? 1 : 0;
        return;
      case SentenceType::kPrdid:
        inputs_used += parse_prdid(*sentence).ok() ? 1 : 0;
        return;
      case SentenceType::kPzen:
        command(*sentence);
        return;
      case SentenceType::kUnknown:
        return;
    }
  }

  void command(const Sentence& sentence) {
    const auto parsed = parse_command(sentence);
    if (!parsed) {
      naks.push_back(parsed.error());
      return;
    }
    if (auto allowed = policy.authorize(parsed->id, 0); !allowed) {
      naks.push_back(allowed.error());
      return;
    }
    if (parsed->id == CommandId::kUnlock) {
      if (auto unlocked = policy.unlock(parsed->unlock_code(), 0); !unlocked) {
        naks.push_back(unlocked.error());
        return;
      }
    }
    apply_setting(*parsed, settings);
    ++commands_acked;
  }

  void bytes(std::string_view stream) {
    for (char c : stream) {
      if (auto text = assembler.push(static_cast<std::byte>(c))) line(*text);
    }
  }
};

// One valid line of every kind the device reads.
const std::vector<std::string>& valid_lines() {
  static const std::vector<std::string> lines = {
      "$GPZDA,201530.00,04,07,2002,00,00*60",
      "$GPRMC,081836,A,3751.65,S,14507.36,E,000.0,360.0,130998,011.3,E*62",
      "$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47",
      "$PASHR,163029.000,158.09,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1*3B",
      "$PRDID,-1.25,0.50,271.30*50",
      with_checksum("PZEN,SET,WEATHER,1013.25,15.5,0.4"),
      with_checksum("PZEN,SET,SITE,-33.8568,151.2153,58.3"),
      with_checksum("PZEN,SET,OUTPUT,ATT,THS"),
  };
  return lines;
}

TEST(MalformedInputTest, ValidLinesAreUsedSoTheDriverCanSeeAChange) {
  Driver driver;
  for (const auto& line : valid_lines()) driver.bytes(line + "\r\n");
  EXPECT_EQ(driver.inputs_used, 5u);
  EXPECT_EQ(driver.commands_acked, 3u);
  EXPECT_FALSE(same(driver.settings, Settings{}));
}

TEST(MalformedInputTest, BadChecksumsAreIgnored) {
  Driver driver;
  for (const auto& line : valid_lines()) {
    std::string bad = line;
    bad[bad.size() - 1] = bad[bad.size() - 1] == '0' ? '1' : '0';
    driver.bytes(bad + "\r\n");
    driver.bytes(line.substr(0, line.size() - 3) + "\r\n");    // no checksum
    driver.bytes(line.substr(0, line.size() - 2) + "ZZ\r\n");  // not hexadecimal
    std::string flipped = line;
    flipped[3] ^= 0x01;  // one changed character under the old checksum
    driver.bytes(flipped + "\r\n");
  }
  EXPECT_EQ(driver.inputs_used, 0u);
  EXPECT_EQ(driver.commands_acked, 0u);
  EXPECT_TRUE(driver.naks.empty());
  EXPECT_TRUE(same(driver.settings, Settings{}));
}

TEST(MalformedInputTest, OverlongAndBinaryLinesAreDroppedAndCounted) {
  Driver driver;
  for (const auto& line : valid_lines()) {
    driver.bytes(line.substr(0, 10) + std::string(90, '1') + line.substr(10) + "\r\n");
    std::string binary = line;
    binary[8] = '\x00';
    driver.bytes(binary + "\r\n");
    binary[8] = '\xC3';
    driver.bytes(binary + "\r\n");
  }
  EXPECT_EQ(driver.assembler.stats().overlong_lines, valid_lines().size());
  EXPECT_EQ(driver.assembler.stats().binary_lines, 2 * valid_lines().size());
  EXPECT_EQ(driver.inputs_used, 0u);
  EXPECT_EQ(driver.commands_acked, 0u);
  EXPECT_TRUE(same(driver.settings, Settings{}));
  // The stream recovers: the next good line is used.
  driver.bytes(valid_lines()[0] + "\r\n");
  EXPECT_EQ(driver.inputs_used, 1u);
}

TEST(MalformedInputTest, WrongFieldCountsAndOutOfRangeValues) {
  Driver driver;
  const char* bad_inputs[] = {
      "GPZDA,201530.00,04,07,2002",
      "GPZDA,201530.00,04,07,2002,00,00,00",
      "GPZDA,201530.00,32,07,2002,00,00",
      "GPRMC,081836,A,3751.65,S,14507.36,E,000.0,360.0",
      "GPRMC,081836,A,9751.65,S,14507.36,E,000.0,360.0,130998,011.3,E",
      "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,",
      "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4e0,M,46.9,M,,",
      "PASHR,163029.000,158.09,T,-0.30,+0.31",
      "PASHR,163029.000,158.09,T,-0.30,+95.31,+0.01,0.029,0.029,0.059,1,1",
      "PASHR,163029.000,400,T,-0.30,+0.31,+0.01,0.029,0.029,0.059,1,1",
      "PRDID,-1.25,0.50",
      "PRDID,-1.25,0.50,271.30,1",
      "PRDID,-1.25,190.50,271.30",
  };
  for (const char* body : bad_inputs) driver.bytes(with_checksum(body) + "\r\n");
  EXPECT_EQ(driver.inputs_used, 0u);

  const std::pair<const char*, NakCode> bad_commands[] = {
      {"PZEN,SET,WEATHER,1013.25,15.5", NakCode::kWrongFieldCount},
      {"PZEN,SET,WEATHER,1013.25,15.5,0.4,1", NakCode::kWrongFieldCount},
      {"PZEN,SET,WEATHER,5000,15.5,0.4", NakCode::kOutOfRange},
      {"PZEN,SET,SITE,-33.8568,181,58.3", NakCode::kOutOfRange},
      {"PZEN,SET,DUT1,NaN", NakCode::kBadValue},
      {"PZEN,SET,RATE,1e1", NakCode::kBadValue},
      {"PZEN,SET,OUTPUT,ALL", NakCode::kBadValue},
      {"PZEN,SET,OPTICS,160,8.4,8.4", NakCode::kLocked},
      {"PZEN,CAL,FACTORY,14,20,5", NakCode::kLocked},
      {"PZEN,CAL,SELF,14,20", NakCode::kWrongFieldCount},
      {"PZEN,CAL,SELF,7,20,5", NakCode::kOutOfRange},
      {"PZEN,UNLOCK,1234", NakCode::kNoMaintenanceCode},
      {"PZEN,REBOOT", NakCode::kUnknownCommand},
  };
  for (const auto& [body, code] : bad_commands) {
    driver.bytes(with_checksum(body) + "\r\n");
    ASSERT_FALSE(driver.naks.empty()) << body;
    EXPECT_EQ(driver.naks.back(), code) << body;
  }
  EXPECT_EQ(driver.naks.size(), std::size(bad_commands));
  EXPECT_EQ(driver.commands_acked, 0u);
  EXPECT_TRUE(same(driver.settings, Settings{}));
}

TEST(MalformedInputTest, RandomBytesChangeNothing) {
  Driver driver;
  // A deterministic stream rich in NMEA's own characters, so that lines start and fields
  // split often.
  const char alphabet[] = "$$$,,,,**PZENSETCALGPZDA0123456789ABCDEF.-+\r\n\x00\xFF";
  std::uint32_t state = 12345;
  std::string stream;
  for (int i = 0; i < 200'000; ++i) {
    state = state * 1664525u + 1013904223u;
    stream += alphabet[(state >> 16) % (sizeof(alphabet) - 1)];
  }
  driver.bytes(stream);
  const AssemblerStats& stats = driver.assembler.stats();
  EXPECT_GT(stats.lines + stats.cut_lines + stats.overlong_lines + stats.binary_lines, 1000u);
  EXPECT_EQ(driver.commands_acked, 0u);
  EXPECT_TRUE(same(driver.settings, Settings{}));
  driver.bytes(valid_lines()[5] + "\r\n");
  EXPECT_EQ(driver.commands_acked, 1u);
}

}  // namespace
}  // namespace zenith::firmware::protocol
