// libFuzzer target: arbitrary bytes through the line assembler, the sentence parser and every
// input-sentence parser. Besides "no crash, no sanitizer report" it checks that a verified
// sentence written again by SentenceWriter parses to the same address and fields.
#include <array>
#include <cstddef>
#include <cstdint>

#include "firmware/protocol/input_sentences.h"
#include "firmware/protocol/nmea.h"

namespace {

using namespace zenith::firmware::protocol;

void check(bool condition) {
  if (!condition) __builtin_trap();
}

void use_line(std::string_view line) {
  const auto sentence = parse_sentence(line);
  if (!sentence) return;
  check(line.size() <= kMaxSentenceChars);
  switch (sentence->type) {
    case SentenceType::kZda:
      (void)parse_zda(*sentence);
      break;
    case SentenceType::kRmc:
      (void)parse_rmc(*sentence);
      break;
    case SentenceType::kGga:
      (void)parse_gga(*sentence);
      break;
    case SentenceType::kPashr: {
      const auto pashr = parse_pashr(*sentence);
      if (pashr) check(pashr->heading_deg >= 0.0 && pashr->heading_deg < 360.0);
      break;
    }
    case SentenceType::kPrdid: {
      const auto prdid = parse_prdid(*sentence);
      if (prdid) check(prdid->pitch_deg >= -90.0 && prdid->pitch_deg <= 90.0);
      break;
    }
    case SentenceType::kPzen:
    case SentenceType::kUnknown:
      break;
  }
  // Round trip: the same fields written again give the same sentence.
  std::array<char, kMaxSentenceChars> buffer;
  SentenceWriter writer(buffer);
  writer.begin(sentence->address);
  for (std::string_view field : sentence->fields) writer.add(field);
  const auto written = writer.finish();
  check(written.ok());
  const auto again = parse_sentence(*written);
  check(again.ok());
  check(again->address == sentence->address);
  check(again->fields.size() == sentence->fields.size());
  for (std::size_t i = 0; i < again->fields.size(); ++i) {
    check(again->fields[i] == sentence->fields[i]);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  LineAssembler assembler;
  for (std::size_t i = 0; i < size; ++i) {
    if (auto line = assembler.push(static_cast<std::byte>(data[i]))) {
      check(line->size() <= kMaxLineChars);
      use_line(*line);
    }
  }
  // The whole input as one line, too (parse_sentence is also called on lines from elsewhere).
  use_line(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
