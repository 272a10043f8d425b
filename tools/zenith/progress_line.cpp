#include "tools/zenith/progress_line.h"

#include <unistd.h>

#include <cstdio>

namespace zenith::tools {

ProgressLine::ProgressLine(bool quiet) : interactive_(!quiet && isatty(STDERR_FILENO) == 1) {}

ProgressLine::~ProgressLine() { finish(); }

void ProgressLine::update(const std::string& text) {
  if (!interactive_) return;
  // Carriage return and "erase to end of line" (ECMA-48 EL): redraw without scrolling.
  std::fprintf(stderr, "\r\033[K%s", text.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressLine::finish() {
  if (!drawn_) return;
  std::fputc('\n', stderr);
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace zenith::tools
