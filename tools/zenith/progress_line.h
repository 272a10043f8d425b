// A one-line progress display on stderr for long CLI work: redrawn in place when stderr is a
// terminal, silent otherwise (logs and pipes get the command's own per-step lines instead) and
// with --quiet. Ends its line when destroyed, so that an error message starts on a fresh line.
#pragma once

#include <string>

namespace zenith::tools {

class ProgressLine {
 public:
  // `quiet`: never draw (the --quiet option).
  explicit ProgressLine(bool quiet);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  // True when the line is drawn (stderr is a terminal and not quiet).
  bool interactive() const { return interactive_; }

  // Replaces the line's text.
  void update(const std::string& text);

  // Ends the line (keeps its last text on the screen).
  void finish();

 private:
  bool interactive_ = false;
  bool drawn_ = false;
};

}  // namespace zenith::tools
