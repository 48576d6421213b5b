// `gptpolicy sim render` through the real binary.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

TEST(SimRender, WritesOnePngPerCameraAndTheirModels) {
  const auto out = std::filesystem::temp_directory_path() /
                   ("gptpolicy_render_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const std::string cmd = std::string(GPTPOLICY_BINARY) + " sim render --task tabletop --seed 4 --out " +
                          out.string() + " > /dev/null";
  ASSERT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0);
  for (const char* cam : {"top", "left_wrist", "right_wrist"}) {
    const auto png = out / (std::string(cam) + ".png");
    ASSERT_TRUE(std::filesystem::exists(png)) << png;
    std::ifstream in(png, std::ios::binary);
    char magic[4];
    in.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG");
    EXPECT_GT(std::filesystem::file_size(png), 2000u);
  }
  std::ifstream cams(out / "cameras.json");
  const auto j = nlohmann::json::parse(cams);
  EXPECT_EQ(j["top"]["width"], 640);
  EXPECT_TRUE(j["right_wrist"].contains("world_from_camera_xyzquat"));
  const std::string bad = std::string(GPTPOLICY_BINARY) + " sim render --task nope --out " +
                          out.string() + " 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  std::filesystem::remove_all(out);
}

// Every task the binary lists renders its initial scene.
TEST(SimRender, WorksForEveryTask) {
  FILE* p = ::popen((std::string(GPTPOLICY_BINARY) + " tasks --json").c_str(), "r");
  std::string text;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) text.append(buf, n);
  ASSERT_EQ(WEXITSTATUS(::pclose(p)), 0);
  const auto tasks = nlohmann::json::parse(text, nullptr, false);
  ASSERT_TRUE(tasks.is_array());
  ASSERT_FALSE(tasks.empty());
  for (const auto& t : tasks) {
    const std::string id = t["id"].get<std::string>();
    const auto out = std::filesystem::temp_directory_path() /
                     ("gptpolicy_render_" + id + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(out);
    const std::string cmd = std::string(GPTPOLICY_BINARY) + " sim render --task " + id +
                            " --seed 3 --width 160 --height 120 --out " + out.string() +
                            " > /dev/null";
    ASSERT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0) << id;
    for (const char* cam : {"top", "left_wrist", "right_wrist"}) {
      const auto png = out / (std::string(cam) + ".png");
      ASSERT_TRUE(std::filesystem::exists(png)) << id << " " << png;
      std::ifstream in(png, std::ios::binary);
      char magic[4];
      in.read(magic, 4);
      EXPECT_EQ(std::string(magic + 1, 3), "PNG") << id;
    }
    std::filesystem::remove_all(out);
  }
}

}  // namespace
