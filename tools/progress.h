// Progress of a long command on stderr: on a terminal one line rewritten in
// place (carriage return), in a log file or pipe plain lines, at most about
// ten per task, so a log holds no carriage returns.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <string>

namespace simucal::tools {

class ProgressLine {
 public:
  ProgressLine() : terminal_(isatty(fileno(stderr)) != 0) {}

  // text: the state after `done` of `total` steps (no newline). Not thread
  // safe: the studies call their progress serialised.
  void Show(int done, int total, const std::string& text) const {
    if (terminal_) {
      std::fprintf(stderr, "\r%s", text.c_str());
      if (done == total) std::fputc('\n', stderr);
      return;
    }
    const int step = std::max(1, total / 10);
    if (done % step == 0 || done == total) std::fprintf(stderr, "%s\n", text.c_str());
  }

 private:
  bool terminal_;
};

}  // namespace simucal::tools
