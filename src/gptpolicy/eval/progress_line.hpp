// A campaign's progress: on a terminal one status line redrawn in place under the lines that
// stay (finished trials, retries, prompts); elsewhere (a log, a pipe, Slurm) plain lines only.
#pragma once

#include <ostream>
#include <string>

namespace gptpolicy::eval {

class ProgressLine {
 public:
  //! live: redraw the status line with a carriage return (the stream is a terminal).
  ProgressLine(std::ostream& out, bool live) : out_(out), live_(live) {}
  ~ProgressLine() { finish(); }
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;

  //! A line that stays (the status line, if drawn, is cleared first and drawn again after).
  void note(const std::string& line);
  //! The campaign's state now: redrawn in place when live; a plain line only if `also_plain`.
  void status(const std::string& line, bool also_plain = false);
  //! Ends a drawn status line with a newline, so what follows starts on its own line.
  void finish();
  bool live() const { return live_; }

 private:
  void clear();
  std::ostream& out_;
  bool live_;
  std::string drawn_;  //!< the status line on screen, empty if none
};

}  // namespace gptpolicy::eval
