// Failures and interrupts end every episode with a finished record: the runner's one guard
// turns any exception into a fault, Ctrl+C (interrupt::request) wakes every wait and stops the
// arms, and a record that cannot be written ends the run as a fault.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include "gptpolicy/agent/episode.hpp"
#include "support/temp_dir.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/providers/model_api.hpp"
#include "gptpolicy/record/run_recorder.hpp"
#include "gptpolicy/sim/task.hpp"
#include "support/fake_api_server.hpp"
#include "support/file_size_limit.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::string kCheckPath =
    R"({"name": "check_path", "arguments": {"poses": [{"left": null, "right": {"pose_xyzquat": [0.3, 0, 0.15, 0, 1, 0, 0]}}], "note": "probe"}})";
const std::string kMoveDown =
    R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0.3, 0, 0.12, 0, 1, 0, 0]}}, "note": "down"}})";
const std::string kDone =
    R"({"name": "done", "arguments": {"summary": "finished", "hindsight": ""}})";

struct Fixture {
  std::unique_ptr<sim::Task> task = sim::make_task("arrange_t_shape");
  sim::SimRobot robot{robot::load_robot_profile("yam"),
                      task->objects_xml(),
                      {.image_width = 160, .image_height = 120}};
  Fixture() {
    task->reset(robot, 0);
    interrupt::prepare();
    interrupt::clear();
  }
  ~Fixture() { interrupt::clear(); }
};

// The run recorder behind the runner, as `gptpolicy run` wires it.
struct RecordObserver : EpisodeObserver {
  explicit RecordObserver(record::RunRecorder& r) : rec(r) {}
  record::RunRecorder& rec;
  void event(json e) override { rec.event(std::move(e)); }
  void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg,
             FrameSource s) override {
    rec.frame(
        step, camera, jpeg,
        s == FrameSource::review ? record::FrameKind::review : record::FrameKind::observation);
  }
  void progress(const json& s) override { rec.status(s); }
  void usage(const json& u) override { rec.usage(u); }
};

struct MemoryObserver : EpisodeObserver {
  std::vector<json> events;
  std::vector<std::pair<int, FrameSource>> frames;
  void event(json e) override { events.push_back(std::move(e)); }
  void frame(int step, const std::string&, const std::vector<std::uint8_t>&,
             FrameSource s) override {
    frames.emplace_back(step, s);
  }
  void progress(const json&) override {}
  void usage(const json&) override {}
  int count(const std::string& type) const {
    int n = 0;
    for (const auto& e : events) n += e["type"] == type;
    return n;
  }
};

fs::path fresh(const std::string& name) { return test::fresh_temp_dir("agent_" + name); }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

// Waits on interrupt::wait_readable like a blocked transfer or terminal read, then answers
// with what it was given (an error, or a reply that must not be executed after the interrupt).
class BlockingProvider : public providers::Provider {
 public:
  explicit BlockingProvider(std::optional<std::string> reply_after = std::nullopt)
      : reply_after_(std::move(reply_after)) {
    if (::pipe(never_) != 0) throw std::runtime_error("pipe");
  }
  ~BlockingProvider() override {
    ::close(never_[0]);
    ::close(never_[1]);
  }
  std::string name() const override { return "blocking"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation&) override {
    entered = true;
    // A generous limit so that a broken test cannot hang; nothing is ever written to the pipe.
    interrupt::wait_readable(never_[0], 60000);
    if (reply_after_) {
      providers::Reply r;
      r.text = *reply_after_;
      return r;
    }
    return unexpected(
        providers::ProviderError{providers::ProviderErrorCode::interrupted, "the transfer was interrupted", false});
  }
  std::atomic<bool> entered{false};

 private:
  std::optional<std::string> reply_after_;
  int never_[2] = {-1, -1};
};

// Runs the episode on a thread and interrupts it once the provider is waiting.
EpisodeResult run_and_interrupt(EpisodeRunner& runner, const std::atomic<bool>& waiting) {
  auto done = std::async(std::launch::async, [&] { return runner.run(); });
  while (!waiting) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  interrupt::request();
  return done.get();
}

TEST(EpisodeInterrupt, ABlockedProviderCallEndsInterruptedWithAFinishedRecord) {
  Fixture f;
  const auto dir = fresh("blocked");
  record::RunRecorder recorder(dir, {{"policy", "blocking"}}, {{"tools", json::array()}});
  RecordObserver obs(recorder);
  BlockingProvider p;
  EpisodeRunner runner(f.robot, p, obs, {.instruction = "x"});
  const auto r = run_and_interrupt(runner, p.entered);
  EXPECT_EQ(r.model_outcome, ModelOutcome::interrupted);
  EXPECT_EQ(r.decisions, 0);
  recorder.finish({{"model_outcome", std::string(to_string(r.model_outcome))}}, 0.0);
  const auto status = read_json(dir / "status.json");
  EXPECT_EQ(status["state"], "finished");
  EXPECT_EQ(status["model_outcome"], "interrupted");
  const auto events = record::read_events(dir);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()["type"], "episode_end");
  EXPECT_EQ(events.back()["model_outcome"], "interrupted");
  fs::remove_all(dir);
}

TEST(EpisodeInterrupt, AReplyArrivingAfterTheInterruptIsNeverExecuted) {
  Fixture f;
  const auto before = f.robot.measure();
  BlockingProvider p(kMoveDown);
  MemoryObserver obs;
  EpisodeRunner runner(f.robot, p, obs, {.instruction = "x"});
  const auto r = run_and_interrupt(runner, p.entered);
  EXPECT_EQ(r.model_outcome, ModelOutcome::interrupted);
  EXPECT_EQ(obs.count("tool_result"), 0);
  EXPECT_EQ(obs.count("episode_end"), 1);
  const auto after = f.robot.measure();
  for (size_t a = 0; a < after.size(); ++a)
    EXPECT_LT((after[a].joint_pos - before[a].joint_pos).cwiseAbs().maxCoeff(), 1e-3);
}

// Answers retryable failures with a long Retry-After: the runner sleeps between attempts.
class RateLimitedProvider : public providers::Provider {
 public:
  std::string name() const override { return "rate_limited"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation&) override {
    ++calls;
    return unexpected(providers::ProviderError{providers::ProviderErrorCode::rate_limited, "slow down", true, 60.0, 429});
  }
  std::atomic<int> calls{0};
};

TEST(EpisodeInterrupt, TheRetrySleepWakesOnTheInterrupt) {
  Fixture f;
  RateLimitedProvider p;
  MemoryObserver obs;
  EpisodeOptions o;
  o.instruction = "x";
  o.retry.max_retries = 3;
  o.retry.total_deadline_s = 600.0;
  EpisodeRunner runner(f.robot, p, obs, o);
  auto done = std::async(std::launch::async, [&] { return runner.run(); });
  while (p.calls < 1) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  interrupt::request();
  // Without the wake-up the runner would sleep 60 s and call again.
  ASSERT_EQ(done.wait_for(std::chrono::seconds(30)), std::future_status::ready);
  const auto r = done.get();
  EXPECT_EQ(r.model_outcome, ModelOutcome::interrupted);
  EXPECT_EQ(p.calls, 1);
}

TEST(EpisodeInterrupt, AStalledModelServerEndsInterrupted) {
  Fixture f;
  testing::FakeApiServer server;
  server.push({200,
               testing::chat_call("done", {{"summary", "x"}, {"hindsight", ""}}, "a").dump(),
               {},
               4.0,
               false});
  providers::ModelApiOptions o;
  o.api = "openai-chat";
  o.model = "loopback";
  o.base_url = server.url("/v1");
  o.api_key = "sk-loopback";
  o.timeout_s =
      3;  // the providers' transfer aborts on the interrupt; the timeout only bounds the test
  auto provider = providers::make_model_provider(o);
  MemoryObserver obs;
  EpisodeRunner runner(f.robot, *provider, obs, {.instruction = "x"});
  auto done = std::async(std::launch::async, [&] { return runner.run(); });
  while (server.requests().empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  interrupt::request();
  const auto r = done.get();
  EXPECT_EQ(r.model_outcome, ModelOutcome::interrupted);
  EXPECT_EQ(r.decisions, 0);
  EXPECT_EQ(obs.count("episode_end"), 1);
}

class ThrowingProvider : public providers::Provider {
 public:
  std::string name() const override { return "throwing"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation&) override {
    throw std::out_of_range("provider blew up");
  }
};

TEST(EpisodeGuard, AnExceptionFromTheProviderEndsTheEpisodeAsAFault) {
  Fixture f;
  ThrowingProvider p;
  MemoryObserver obs;
  const auto r = EpisodeRunner(f.robot, p, obs, {.instruction = "x"}).run();
  EXPECT_EQ(r.model_outcome, ModelOutcome::fault);
  EXPECT_EQ(r.message, "provider blew up");
  ASSERT_EQ(obs.count("episode_end"), 1);
  EXPECT_EQ(obs.events.back()["model_outcome"], "fault");
}

// An observer whose frame store fails, as a full disk does.
struct FailingFrames : MemoryObserver {
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {
    throw std::runtime_error("frames: no space left");
  }
};

TEST(EpisodeGuard, AnExceptionFromTheObserverEndsTheEpisodeAsAFault) {
  Fixture f;
  BlockingProvider never_called;
  FailingFrames obs;
  const auto r = EpisodeRunner(f.robot, never_called, obs, {.instruction = "x"}).run();
  EXPECT_EQ(r.model_outcome, ModelOutcome::fault);
  EXPECT_EQ(r.message, "frames: no space left");
  EXPECT_FALSE(never_called.entered);
}

using test::FileSizeLimit;

class ListProvider : public providers::Provider {
 public:
  explicit ListProvider(std::vector<std::string> replies) : replies_(std::move(replies)) {}
  std::string name() const override { return "list"; }
  Expected<providers::Reply, providers::ProviderError> decide(
      const context::Conversation&) override {
    if (next_ >= replies_.size())
      return unexpected(providers::ProviderError{providers::ProviderErrorCode::replay_exhausted, "end", false});
    providers::Reply r;
    r.text = replies_[next_++];
    return r;
  }

 private:
  std::vector<std::string> replies_;
  size_t next_ = 0;
};

TEST(EpisodeRecord, AFailedEventWriteEndsTheRunAsAFaultAndTheStatusSaysSo) {
  Fixture f;
  const auto dir = fresh("fsize");
  ListProvider p(std::vector<std::string>(60, kCheckPath));
  EpisodeResult r;
  {
    record::RunRecorder recorder(dir, {{"policy", "list"}}, {{"tools", json::array()}});
    RecordObserver obs(recorder);
    {
      FileSizeLimit limit(48 * 1024);  // events.jsonl passes it within a few decisions
      r = EpisodeRunner(f.robot, p, obs, {.instruction = "x", .max_decisions = 60}).run();
    }
    recorder.finish(
        {{"model_outcome", std::string(to_string(r.model_outcome))}, {"error", r.message}}, 0.0);
  }
  EXPECT_EQ(r.model_outcome, ModelOutcome::fault);
  EXPECT_LT(r.decisions, 60);
  EXPECT_NE(r.message.find("events.jsonl"), std::string::npos) << r.message;
  const auto status = read_json(dir / "status.json");
  EXPECT_EQ(status["state"], "finished");
  EXPECT_EQ(status["model_outcome"], "fault");
  ASSERT_TRUE(status["record_error"].is_string());
  EXPECT_NE(status["record_error"].get<std::string>().find("events.jsonl"), std::string::npos);
  // Every event before the failure is intact; nothing was appended behind the cut line.
  const auto events = record::read_events(dir);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front()["type"], "episode_start");
  EXPECT_LE(fs::file_size(dir / "events.jsonl"), 48u * 1024u);
  fs::remove_all(dir);
}

TEST(EpisodeReview, TheReviewKeepsItsOwnFramesBesideTheStepsFrames) {
  Fixture f;
  ListProvider model({kDone});
  ListProvider reviewer({R"({"verdict": "accept", "reason": "looks complete"})"});
  MemoryObserver obs;
  EpisodeOptions o;
  o.instruction = "arrange";
  o.reviewer = &reviewer;
  const auto r = EpisodeRunner(f.robot, model, obs, o).run();
  EXPECT_EQ(r.model_outcome, ModelOutcome::done);
  int observation = 0, review = 0;
  for (const auto& [step, source] : obs.frames) {
    EXPECT_EQ(step, 0);
    (source == FrameSource::review ? review : observation)++;
  }
  EXPECT_EQ(observation, 3);
  EXPECT_EQ(review, 3);
}

TEST(EpisodeReview, ReviewFramesAreStoredUnderTheirOwnNames) {
  Fixture f;
  const auto dir = fresh("review");
  ListProvider model({kDone});
  ListProvider reviewer({R"({"verdict": "accept", "reason": "ok"})"});
  {
    record::RunRecorder recorder(dir, json::object(), json::object());
    RecordObserver obs(recorder);
    EpisodeOptions o;
    o.instruction = "arrange";
    o.reviewer = &reviewer;
    EpisodeRunner(f.robot, model, obs, o).run();
  }
  for (const char* cam : {"top", "left_wrist", "right_wrist"}) {
    const auto step = dir / "frames" / (record::frame_prefix(0) + cam + ".jpg");
    const auto rev = dir / "frames" / (record::frame_prefix(0) + "review-" + cam + ".jpg");
    ASSERT_TRUE(fs::exists(step)) << step;
    ASSERT_TRUE(fs::exists(rev)) << rev;
    EXPECT_GT(fs::file_size(step), 0u);
    EXPECT_GT(fs::file_size(rev), 0u);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::agent
