// scripts/digest_files.cmake: the digest in every task reference's cache key changes with any
// input file's content or name, not with where the tree lives, and the header is rewritten only
// on a change (so an unchanged digest recompiles nothing).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A minimal tree: one file in each kind of input directory.
void make_tree(const fs::path& root) {
  write(root / "src/gptpolicy/sim/a.cpp", "int a;\n");
  write(root / "src/gptpolicy/motion/b.hpp", "int b;\n");
  write(root / "assets/robots/yam/arm.mjcf", "<mujoco/>\n");
  write(root / "assets/scenes/tabletop.xml", "<mujoco/>\n");
  write(root / "src/gptpolicy/providers/c.cpp", "int c;\n");  // not an input
}

// Runs the script; returns the digest it wrote.
std::string digest(const fs::path& root, const fs::path& out) {
  const std::string cmd = "cmake -DROOT=" + root.string() + " -DOUT=" + out.string() + " -P " +
                          GPTPOLICY_SOURCE_DIR + "/scripts/digest_files.cmake 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0) << cmd;
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  std::smatch m;
  const std::regex line(R"re(kReferenceInputsDigest = "([0-9a-f]{64})")re");
  EXPECT_TRUE(std::regex_search(text, m, line)) << text;
  return m.size() > 1 ? m[1].str() : "";
}

TEST(ReferenceInputsDigest, FollowsContentAndNamesNotTheTreesPlace) {
  const fs::path dir = gptpolicy::test::fresh_temp_dir("digest");
  make_tree(dir / "one");
  make_tree(dir / "two");
  const fs::path out = dir / "out" / "digest.hpp";
  const std::string d1 = digest(dir / "one", out);
  EXPECT_EQ(digest(dir / "two", dir / "out2.hpp"), d1);  // another place, same digest

  const auto written = fs::last_write_time(out);
  fs::last_write_time(out, written - std::chrono::hours(1));
  EXPECT_EQ(digest(dir / "one", out), d1);
  EXPECT_EQ(fs::last_write_time(out), written - std::chrono::hours(1));  // not rewritten

  write(dir / "one/src/gptpolicy/providers/c.cpp", "int c = 1;\n");  // not an input
  EXPECT_EQ(digest(dir / "one", out), d1);
  write(dir / "one/src/gptpolicy/sim/a.cpp", "int a = 1;\n");  // an input's content
  const std::string d2 = digest(dir / "one", out);
  EXPECT_NE(d2, d1);
  fs::rename(dir / "one/assets/scenes/tabletop.xml", dir / "one/assets/scenes/other.xml");
  EXPECT_NE(digest(dir / "one", out), d2);  // an input's name
  fs::remove_all(dir);
}

}  // namespace
