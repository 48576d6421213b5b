#include "gptpolicy/context/keyframe_cache.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

namespace gptpolicy::context {
namespace {

std::filesystem::path fresh(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("gptpolicy_kfcache_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

KeyframeCandidates candidates(int n) {
  KeyframeCandidates c;
  c.cameras = {"top"};
  for (int i = 0; i < n; ++i) {
    Candidate x;
    x.t_s = 0.25 * i;
    x.views["top"] = {i, x.t_s};
    c.candidates.push_back(x);
  }
  return c;
}

KeyframeSelection selection() {
  KeyframeSelection s;
  s.selector = "model";
  s.summary = "opens the box";
  s.keyframes.push_back({0, "start", "set up", "box closed", "", "first frame", {}});
  s.keyframes.push_back({3, "lift", "open", "lid up", "lid off", "lid moves", {{"left", "holds"}}});
  return s;
}

TEST(KeyframeCache, StoresAndLoadsASelection) {
  const auto dir = fresh("roundtrip");
  const KeyframeCache cache(dir);
  const auto c = candidates(4);
  std::vector<std::string> warnings;
  const auto key = KeyframeCache::key({{"instruction", "open"}});
  EXPECT_FALSE(cache.load(key, c, warnings));
  cache.store(key, selection(), c, warnings);
  EXPECT_TRUE(warnings.empty());
  const auto got = cache.load(key, c, warnings);
  ASSERT_TRUE(got);
  EXPECT_EQ(to_json(*got), to_json(selection()));
  // Written through a temporary file: only the entry remains.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(KeyframeCache, ACorruptOrForeignEntryIsIgnoredWithAWarning) {
  const auto dir = fresh("corrupt");
  const KeyframeCache cache(dir);
  const auto c = candidates(4);
  std::vector<std::string> warnings;
  const auto key = KeyframeCache::key({{"instruction", "open"}});
  cache.store(key, selection(), c, warnings);
  // Made from other candidates (other times): not used.
  EXPECT_FALSE(cache.load(key, candidates(5), warnings));
  ASSERT_EQ(warnings.size(), 1u);
  for (
      const std::string garbage :
      {"{not json", "[]", R"({"selection": {"selector": "model", "keyframes": [{"index": 9}]},
            "candidate_times_s": [0, 0.25, 0.5, 0.75]})",
       R"({"selection": {"keyframes": [{"index": 1}]}, "candidate_times_s": [0, 0.25, 0.5, 0.75]})",
       R"({"selection": 1, "candidate_times_s": null})"}) {
    std::ofstream(cache.entry_path(key), std::ios::trunc) << garbage;
    warnings.clear();
    EXPECT_FALSE(cache.load(key, c, warnings)) << garbage;
    ASSERT_EQ(warnings.size(), 1u) << garbage;
    EXPECT_NE(warnings[0].find("ignored"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(KeyframeCache, KeysDifferWithTheIdentityAndHashesWithTheContent) {
  EXPECT_EQ(KeyframeCache::key({{"instruction", "a"}}), KeyframeCache::key({{"instruction", "a"}}));
  EXPECT_NE(KeyframeCache::key({{"instruction", "a"}}), KeyframeCache::key({{"instruction", "b"}}));
  EXPECT_EQ(content_hash("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_NE(content_hash("abcdefgh1"), content_hash("abcdefgh2"));
  EXPECT_NE(content_hash(""), content_hash(std::string(1, '\0')));
  const auto dir = fresh("hash");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "a.bin", std::ios::binary) << std::string(3 << 20, 'x');
  std::ofstream(dir / "b.bin", std::ios::binary) << std::string(3 << 20, 'x') << "y";
  EXPECT_EQ(file_content_hash(dir / "a.bin"), content_hash(std::string(3 << 20, 'x')));
  EXPECT_NE(file_content_hash(dir / "a.bin"), file_content_hash(dir / "b.bin"));
  EXPECT_THROW(file_content_hash(dir / "missing.bin"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(KeyframeCache, DefaultDirectoryFollowsXdgCacheHome) {
  const char* old = std::getenv("XDG_CACHE_HOME");
  const std::string saved = old ? old : "";
  ::setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
  EXPECT_EQ(default_keyframe_cache_dir(), std::filesystem::path("/tmp/xdg/gptpolicy/keyframes"));
  ::unsetenv("XDG_CACHE_HOME");
  if (const char* home = std::getenv("HOME")) {
    EXPECT_EQ(default_keyframe_cache_dir(),
              std::filesystem::path(home) / ".cache" / "gptpolicy" / "keyframes");
  }
  if (old) ::setenv("XDG_CACHE_HOME", saved.c_str(), 1);
}

}  // namespace
}  // namespace gptpolicy::context
