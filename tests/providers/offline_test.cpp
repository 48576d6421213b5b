#include "gptpolicy/providers/offline.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace gptpolicy::providers {
namespace {

TEST(Replay, ObjectLinesAreSentAsObjectsOtherLinesAsTheyAreThenExhausted) {
  const auto path = std::filesystem::temp_directory_path() / ("replay_" + std::to_string(::getpid()));
  std::ofstream(path) << "{\"name\": \"done\",   \"arguments\": {}}\n"
                      << "```json\n"
                      << "I think I should move\n"
                      << "{\"broken\": \n";
  ReplayProvider p(path.string());
  context::Conversation c;
  EXPECT_EQ(p.decide(c)->text, R"({"name": "done",   "arguments": {}})");
  EXPECT_EQ(p.decide(c)->text, "```json");
  EXPECT_EQ(p.decide(c)->text, "I think I should move");
  EXPECT_EQ(p.decide(c)->text, "{\"broken\": ");
  auto end = p.decide(c);
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().code, "replay_exhausted");
  std::filesystem::remove(path);
  EXPECT_THROW(ReplayProvider("/nonexistent/replies.txt"), std::runtime_error);
}

TEST(Noop, AlwaysCallsDone) {
  NoopProvider p;
  context::Conversation c;
  EXPECT_NE(p.decide(c)->text.find("\"done\""), std::string::npos);
}

TEST(Human, ReadsOneLinePerDecisionAndAnEmptyLineStops) {
  std::istringstream in("{\"name\": \"done\", \"arguments\": {\"summary\": \"x\", \"hindsight\": \"\"}}\n\n");
  std::ostringstream out;
  HumanProvider p(in, out);
  context::Conversation c;
  c.step = 4;
  EXPECT_EQ(p.decide(c)->text.substr(0, 9), "{\"name\": ");
  EXPECT_NE(out.str().find("step 4"), std::string::npos);
  EXPECT_EQ(p.decide(c).error().code, "interrupted");
}

TEST(Scripted, RepliesWithTheOraclesText) {
  int n = 0;
  ScriptedProvider p([&] { return "reply " + std::to_string(n++); });
  context::Conversation c;
  EXPECT_EQ(p.decide(c)->text, "reply 0");
  EXPECT_EQ(p.decide(c)->text, "reply 1");
}

}  // namespace
}  // namespace gptpolicy::providers
