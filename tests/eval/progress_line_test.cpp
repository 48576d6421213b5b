#include "gptpolicy/eval/progress_line.hpp"

#include <gtest/gtest.h>

#include <sstream>

using gptpolicy::eval::ProgressLine;

TEST(ProgressLine, LiveRedrawsTheStatusInPlaceUnderTheLinesThatStay) {
  std::ostringstream out;
  {
    ProgressLine p(out, true);
    p.status("1/3");
    p.status("2/3");
    p.note("trial b: success");
    p.status("3/3");
  }
  EXPECT_EQ(out.str(),
            "\r\033[K1/3\r\033[K2/3\r\033[Ktrial b: success\n2/3\r\033[K3/3\n");
}

TEST(ProgressLine, PlainWritesOnlyWholeLines) {
  std::ostringstream out;
  {
    ProgressLine p(out, false);
    p.status("1/3");
    p.note("trial a: failure");
    p.status("done", true);
  }
  EXPECT_EQ(out.str(), "trial a: failure\ndone\n");
}

TEST(ProgressLine, ANoteBeforeAnyStatusNeedsNoClearing) {
  std::ostringstream out;
  ProgressLine p(out, true);
  p.note("first");
  p.finish();
  EXPECT_EQ(out.str(), "first\n");
}
