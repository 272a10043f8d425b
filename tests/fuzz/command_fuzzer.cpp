// libFuzzer target: arbitrary bytes as the body of a $PZEN command (the fuzzer gets a valid
// checksum for free, so it explores the command grammar). Checks that an accepted command
// changes only its setting, that its ACK always fits in one sentence, and that every NAK does.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "firmware/protocol/access_policy.h"
#include "firmware/protocol/command.h"
#include "firmware/protocol/response.h"

namespace {

using namespace zenith::firmware::protocol;

void check(bool condition) {
  if (!condition) __builtin_trap();
}

constexpr char kHex[] = "0123456789ABCDEF";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // "$PZEN," + body + "*hh"; bodies too long for a sentence are cut.
  std::array<char, kMaxLineChars> line;
  std::size_t length = 0;
  for (char c : std::string_view("$PZEN,")) line[length++] = c;
  for (std::size_t i = 0; i < size && length < kMaxLineChars - 3; ++i) {
    line[length++] = static_cast<char>(data[i]);
  }
  const std::uint8_t sum = nmea_checksum(std::string_view(line.data() + 1, length - 1));
  line[length++] = '*';
  line[length++] = kHex[sum >> 4];
  line[length++] = kHex[sum & 0x0F];

  const auto sentence = parse_sentence(std::string_view(line.data(), length));
  if (!sentence) return 0;
  std::array<char, kMaxSentenceChars> out;
  const CommandId id = identify_command(*sentence);
  const auto command = parse_command(*sentence);
  if (!command) {
    const auto nak = format_nak(out, id, command.error());
    check(nak.ok() && parse_sentence(*nak).ok());
    return 0;
  }
  check(command->id == id);
  Settings settings;
  const bool changed = apply_setting(*command, settings);
  check(changed == (is_setting_command(id) && command_name(id)[0] == 'S'));
  const auto ack = format_ack(out, *command, settings);
  check(ack.ok() && parse_sentence(*ack).ok());
  AccessPolicy policy;
  if (id == CommandId::kUnlock) {
    const auto unlocked = policy.unlock(command->unlock_code(), 0);
    check(!unlocked.ok() && unlocked.error() == NakCode::kNoMaintenanceCode);
  }
  check(policy.authorize(id, 0).ok() == !AccessPolicy::needs_unlock(id));
  return 0;
}
