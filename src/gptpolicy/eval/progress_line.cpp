#include "gptpolicy/eval/progress_line.hpp"

namespace gptpolicy::eval {

namespace {
constexpr const char* kClearLine = "\r\033[K";  // back to column 0, erase to the end
}

void ProgressLine::clear() {
  if (live_ && !drawn_.empty()) out_ << kClearLine;
}

void ProgressLine::note(const std::string& line) {
  clear();
  out_ << line << "\n";
  if (live_ && !drawn_.empty()) out_ << drawn_;
  out_.flush();
}

void ProgressLine::status(const std::string& line, bool also_plain) {
  if (!live_) {
    if (also_plain) out_ << line << "\n" << std::flush;
    return;
  }
  out_ << kClearLine << line << std::flush;
  drawn_ = line;
}

void ProgressLine::finish() {
  if (live_ && !drawn_.empty()) out_ << "\n" << std::flush;
  drawn_.clear();
}

}  // namespace gptpolicy::eval
