// A null-modem cable made of two pseudo-terminals, for running zenithd on a host: what one side
// writes the other reads. Each side's slave is a tty that `zenithd --serial` or
// `zenith console --serial` opens through a symbolic link (e.g. /tmp/zenith-device and
// /tmp/zenith-host). Host code: failures throw CommandError.
#pragma once

#include <string>

namespace zenith::tools::console {

// Creates the pair and its two links, prints them, relays bytes until interrupted (SIGINT,
// SIGTERM), then removes the links. A link path that exists and is not a symbolic link is
// refused.
void run_pty_pair(const std::string& link_a, const std::string& link_b);

}  // namespace zenith::tools::console
