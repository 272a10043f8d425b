#include "tools/zenith/console/pty_pair.h"

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "tools/zenith/cli_support.h"
#include "tools/zenith/console/device_link.h"

namespace zenith::tools::console {
namespace {

constexpr int kPollMs = 200;

// One pseudo-terminal: the master the relay uses and the slave kept open (raw) so that its
// settings stay and the master never sees a hang-up while the programs come and go.
class Pty {
 public:
  Pty() {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) fail("posix_openpt");
    std::array<char, 128> name{};
    if (::ptsname_r(master_, name.data(), name.size()) != 0) fail("ptsname");
    slave_path_ = name.data();
    slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    termios settings{};
    if (slave_ < 0 || ::tcgetattr(slave_, &settings) != 0) fail(slave_path_.c_str());
    ::cfmakeraw(&settings);
    if (::tcsetattr(slave_, TCSANOW, &settings) != 0) fail(slave_path_.c_str());
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  ~Pty() {
    if (slave_ >= 0) ::close(slave_);
    if (master_ >= 0) ::close(master_);
  }
  int master() const { return master_; }
  const std::string& slave_path() const { return slave_path_; }

 private:
  [[noreturn]] static void fail(const char* what) {
    throw CommandError(ExitStatus::kUnreadableInput,
                       std::string("cannot create a pseudo-terminal (") + what +
                           "): " + std::strerror(errno) + " — is /dev/pts mounted?");
  }
  int master_ = -1;
  int slave_ = -1;
  std::string slave_path_;
};

void make_link(const std::string& link, const std::string& target) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::file_status status = fs::symlink_status(link, error);
  if (fs::exists(status) && !fs::is_symlink(status)) {
    throw CommandError(ExitStatus::kUsage,
                       link + " exists and is not a symbolic link: give another path");
  }
  fs::remove(link, error);
  fs::create_symlink(target, link, error);
  if (error) {
    throw CommandError(ExitStatus::kUnreadableInput, "cannot create the link " + link + ": " +
                                                         error.message() +
                                                         " — choose a writable folder (e.g. /tmp)");
  }
}

// Moves what `from` has to `to`; bytes the other side has no room for are dropped, as on a
// cable nobody listens to.
void relay(int from, int to) {
  std::array<char, 4096> buffer{};
  const ssize_t n = ::read(from, buffer.data(), buffer.size());
  if (n <= 0) return;
  ssize_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(to, buffer.data() + done, static_cast<std::size_t>(n - done));
    if (w <= 0) return;
    done += w;
  }
}

}  // namespace

void run_pty_pair(const std::string& link_a, const std::string& link_b) {
  install_interrupt_handler();
  const Pty a;
  const Pty b;
  make_link(link_a, a.slave_path());
  make_link(link_b, b.slave_path());
  std::printf("%s (%s) <-> %s (%s)\n", link_a.c_str(), a.slave_path().c_str(), link_b.c_str(),
              b.slave_path().c_str());
  std::fflush(stdout);
  while (!interrupted()) {
    std::array<pollfd, 2> fds{{{a.master(), POLLIN, 0}, {b.master(), POLLIN, 0}}};
    if (::poll(fds.data(), fds.size(), kPollMs) <= 0) continue;
    if ((fds[0].revents & POLLIN) != 0) relay(a.master(), b.master());
    if ((fds[1].revents & POLLIN) != 0) relay(b.master(), a.master());
  }
  std::error_code error;
  std::filesystem::remove(link_a, error);
  std::filesystem::remove(link_b, error);
}

}  // namespace zenith::tools::console
