#include "gptpolicy/providers/offline.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>

#include "gptpolicy/interrupt.hpp"

namespace gptpolicy::providers {
namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
}

TEST(Replay, ObjectLinesAreSentAsObjectsOtherLinesAsTheyAreThenExhausted) {
  const auto path = temp_file("replay");
  std::ofstream(path) << "{\"name\": \"done\",   \"arguments\": {}}\n"
                      << "```json\n"
                      << "I think I should move\r\n"
                      << "{\"broken\": \n";
  ReplayProvider p(path.string());
  context::Conversation c;
  EXPECT_EQ(p.decide(c)->text, R"({"name": "done",   "arguments": {}})");
  EXPECT_EQ(p.decide(c)->text, "```json");
  EXPECT_EQ(p.decide(c)->text, "I think I should move");
  EXPECT_EQ(p.decide(c)->text, "{\"broken\": ");
  auto end = p.decide(c);
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().code, ProviderErrorCode::replay_exhausted);
  std::filesystem::remove(path);
  EXPECT_THROW(ReplayProvider("/nonexistent/replies.txt"), std::runtime_error);
}

TEST(Replay, ALineOverTheReplyLimitIsKeptJustOverItAndTheNextLineFollows) {
  const auto path = temp_file("replay_long");
  std::ofstream(path) << std::string(5000, 'a') << "\n{\"name\": \"done\"}\n";
  ReplayProvider p(path.string(), 1000);
  context::Conversation c;
  // limit + 1 bytes: enough for the protocol to refuse it as too_large, nothing more buffered.
  EXPECT_EQ(p.decide(c)->text, std::string(1001, 'a'));
  EXPECT_EQ(p.decide(c)->text, "{\"name\": \"done\"}");
  std::filesystem::remove(path);
}

TEST(Replay, AFileOverTheCapIsRefusedWithItsName) {
  const auto path = temp_file("replay_huge");
  std::ofstream(path) << std::string(4096, 'x') << "\n";
  try {
    ReplayProvider p(path.string(), 1 << 20, 1024);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("larger than 1024"), std::string::npos);
  }
  std::filesystem::remove(path);
}

TEST(Noop, AlwaysCallsDone) {
  NoopProvider p;
  context::Conversation c;
  EXPECT_NE(p.decide(c)->text.find("\"done\""), std::string::npos);
}

struct Pipe {
  int fds[2] = {-1, -1};
  Pipe() { EXPECT_EQ(::pipe(fds), 0); }
  ~Pipe() {
    for (int fd : fds)
      if (fd >= 0) ::close(fd);
  }
  void write(const std::string& s) {
    ASSERT_EQ(::write(fds[1], s.data(), s.size()), static_cast<ssize_t>(s.size()));
  }
  void close_write() {
    ::close(fds[1]);
    fds[1] = -1;
  }
};

TEST(Human, ReadsOneLinePerDecisionFromAPipeAndAnEmptyLineStops) {
  Pipe pipe;
  pipe.write("{\"name\": \"done\", \"arguments\": {\"summary\": \"x\", \"hindsight\": \"\"}}\n\n");
  std::ostringstream out;
  HumanProvider p(pipe.fds[0], out);
  context::Conversation c;
  c.step = 4;
  EXPECT_EQ(p.decide(c)->text.substr(0, 9), "{\"name\": ");
  EXPECT_NE(out.str().find("step 4"), std::string::npos);
  EXPECT_EQ(p.decide(c).error().code, ProviderErrorCode::interrupted);
}

TEST(Human, TwoLinesInOneReadAreTwoDecisionsAndEndOfInputStops) {
  Pipe pipe;
  pipe.write("first\r\nsecond\nthird");
  pipe.close_write();
  std::ostringstream out;
  HumanProvider p(pipe.fds[0], out);
  context::Conversation c;
  EXPECT_EQ(p.decide(c)->text, "first");
  EXPECT_EQ(p.decide(c)->text, "second");
  EXPECT_EQ(p.decide(c)->text, "third");
  EXPECT_EQ(p.decide(c).error().code, ProviderErrorCode::interrupted);
}

TEST(Human, ALongLineIsBoundedAndTheRestOfItIsDropped) {
  Pipe pipe;
  std::ostringstream out;
  HumanProvider p(pipe.fds[0], out, 100);
  // Written from a thread: the pipe buffer is smaller than the line.
  std::thread writer([&] {
    pipe.write(std::string(200000, 'z') + "\nnext\n");
    pipe.close_write();
  });
  context::Conversation c;
  EXPECT_EQ(p.decide(c)->text, std::string(101, 'z'));
  EXPECT_EQ(p.decide(c)->text, "next");
  writer.join();
}

TEST(Human, ASayLineIsAnOperatorMessageAndTheReplyIsTheNextLine) {
  Pipe pipe;
  pipe.write("say  the red block is slipping \nsay\nsay \n{\"name\": \"x\"}\nsay later\n");
  pipe.close_write();
  std::ostringstream out;
  HumanProvider p(pipe.fds[0], out);
  context::Conversation c;
  c.step = 2;
  EXPECT_TRUE(p.operator_messages().poll().empty());
  EXPECT_EQ(p.decide(c)->text, "{\"name\": \"x\"}");
  const auto messages = p.operator_messages().poll();
  ASSERT_EQ(messages.size(), 1u);  // a bare "say" is no message
  EXPECT_EQ(messages[0].source, "terminal");
  EXPECT_EQ(messages[0].text, "the red block is slipping");
  EXPECT_NE(out.str().find("say what?"), std::string::npos);
  EXPECT_NE(out.str().find("kept for the next decision"), std::string::npos);
  // A message then the end of input: the message is kept, the episode ends.
  EXPECT_EQ(p.decide(c).error().code, ProviderErrorCode::interrupted);
  ASSERT_EQ(p.operator_messages().poll().size(), 1u);
  EXPECT_TRUE(p.operator_messages().poll().empty());
}

TEST(Human, AnInterruptEndsTheWaitForTheOperator) {
  interrupt::prepare();
  interrupt::clear();
  Pipe pipe;  // nothing is ever written
  std::ostringstream out;
  HumanProvider p(pipe.fds[0], out);
  context::Conversation c;
  auto reply = std::async(std::launch::async, [&] { return p.decide(c); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  interrupt::request();
  ASSERT_EQ(reply.wait_for(std::chrono::seconds(20)), std::future_status::ready);
  const auto r = reply.get();
  interrupt::clear();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ProviderErrorCode::interrupted);
  EXPECT_NE(r.error().message.find("interrupted"), std::string::npos);
}

TEST(Scripted, RepliesWithTheOraclesText) {
  int n = 0;
  ScriptedProvider p([&] { return "reply " + std::to_string(n++); });
  context::Conversation c;
  EXPECT_EQ(p.decide(c)->text, "reply 0");
  EXPECT_EQ(p.decide(c)->text, "reply 1");
}

TEST(ProviderErrorCodes, HaveTheirNames) {
  EXPECT_EQ(to_string(ProviderErrorCode::bad_response), "bad_response");
  EXPECT_EQ(to_string(ProviderErrorCode::replay_exhausted), "replay_exhausted");
  EXPECT_EQ(to_string(ProviderErrorCode::too_large), "too_large");
}

}  // namespace
}  // namespace gptpolicy::providers
