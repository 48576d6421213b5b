// scripts/oracle_success.sh, the short version: one seed of arrange_t_shape, and its refusals.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <regex>
#include <string>

namespace {

struct Result {
  int exit_code;
  std::string out;
};

Result script(const std::string& args) {
  const std::string cmd = std::string("GPTPOLICY_BIN=") + GPTPOLICY_BINARY + " " +
                          GPTPOLICY_SOURCE_DIR + "/scripts/oracle_success.sh " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  return {WEXITSTATUS(::pclose(p)), out};
}

TEST(OracleSuccessScript, OneSeedOfTheTShape) {
  const auto r = script("--seeds 1 arrange_t_shape");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // task robot success rate decisions rtf noop
  const std::regex line(R"(arrange_t_shape\s+yam\s+1/1\s+100%\s+(\d+)\s+([0-9.]+)\s+0/1)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, line)) << r.out;
  EXPECT_GT(std::stoi(m[1]), 1);
  EXPECT_GT(std::stod(m[2]), 0.0);
}

TEST(OracleSuccessScript, RefusesWhatItCannotRun) {
  for (const char* args :
       {"--seeds 0 arrange_t_shape", "--seeds x", "--frobnicate", "juggle", "tabletop"}) {
    const auto r = script(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
  }
}

}  // namespace
