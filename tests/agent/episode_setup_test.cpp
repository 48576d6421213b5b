// Episode set-up: every option is checked before anything is written, and the labels keep
// the simulator's check beside the operator's.
#include "gptpolicy/agent/episode_setup.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "gptpolicy/perception/image.hpp"
#include "support/temp_dir.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

fs::path fresh(const std::string& name) { return test::fresh_temp_dir("setup_" + name); }

EpisodeConfig noop_config(const fs::path& out) {
  EpisodeConfig c;
  c.policy = "noop";
  c.context = "none";
  c.video_fps = 0.0;
  c.out = out.string();
  return c;
}

// The option a refused configuration names.
std::string refused_option(const EpisodeConfig& c) {
  try {
    validate(c);
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(e.option() + ": ", 0), 0u) << e.what();
    return e.option();
  }
  return "(accepted)";
}

// Without --context a task runs in its default condition: goal_image when it has a goal image,
// else none; a condition it cannot show without a reference is refused.
TEST(EpisodeSetup, TheDefaultContextIsTheTasksOwn) {
  auto c = noop_config(fresh("default_context"));
  c.context.clear();
  c.task = "arrange_t_shape";
  EXPECT_EQ(validate(c).plain.context, "goal_image");
  c.task = "remove_reinsert_plug";
  EXPECT_EQ(validate(c).plain.context, "none");
  c.context = "goal_image";
  EXPECT_EQ(refused_option(c), "--context");
}

TEST(EpisodeSetup, EveryBadValueIsRefusedNamingItsOption) {
  const auto out = fresh("refused");
  const auto base = noop_config(out);
  auto with = [&](auto change) {
    EpisodeConfig c = base;
    change(c);
    return refused_option(c);
  };
  EXPECT_EQ(with([](auto& c) { c.history = "bogus"; }), "--history");
  EXPECT_EQ(with([](auto& c) { c.history = "summarize -3"; }), "--history");
  EXPECT_EQ(with([](auto& c) { c.task = "juggle"; }), "--task");
  EXPECT_EQ(with([](auto& c) { c.task = "../tasks/arrange_t_shape"; }), "--task");
  EXPECT_EQ(with([](auto& c) { c.robot = "no_such_robot"; }), "--robot");
  EXPECT_EQ(with([](auto& c) { c.policy = "telepathy"; }), "--policy");
  EXPECT_EQ(with([](auto& c) { c.policy = "replay"; }), "--replay");
  EXPECT_EQ(with([](auto& c) { c.policy = "replay", c.replay = "/no/such/replies.txt"; }),
            "--replay");
  EXPECT_EQ(with([](auto& c) { c.policy = "replay", c.replay = "/tmp"; }), "--replay");
  EXPECT_EQ(with([](auto& c) { c.policy = "openai-responses"; }), "--model");
  EXPECT_EQ(
      with([](auto& c) { c.policy = "anthropic", c.model = "m", c.key_file = "/no/such/key"; }),
      "--key-file");
  EXPECT_EQ(with([](auto& c) { c.review_policy = "openai-chat"; }), "--review-model");
  EXPECT_EQ(with([](auto& c) { c.review_policy = "noop"; }), "--review-policy");
  EXPECT_EQ(with([](auto& c) { c.context = "hri"; }), "(accepted)");
  EXPECT_EQ(with([](auto& c) { c.context = "self_history"; }), "(accepted)");
  EXPECT_EQ(with([](auto& c) { c.context = "dreams"; }), "--context");
  EXPECT_EQ(with([](auto& c) { c.label = "maybe"; }), "--label");
  EXPECT_EQ(with([](auto& c) { c.tool_mode = "xml"; }), "--tool-mode");
  EXPECT_EQ(with([](auto& c) { c.max_decisions = 0; }), "--max-decisions");
  EXPECT_EQ(with([](auto& c) { c.max_protocol_errors = -1; }), "--max-protocol-errors");
  EXPECT_EQ(with([](auto& c) { c.retries = -1; }), "--retries");
  EXPECT_EQ(with([](auto& c) { c.max_reviews = -1; }), "--max-reviews");
  EXPECT_EQ(with([](auto& c) { c.video_fps = -2; }), "--video-fps");
  EXPECT_EQ(with([](auto& c) { c.video_fps = NAN; }), "--video-fps");
  EXPECT_EQ(with([](auto& c) { c.timeout_s = 0; }), "--timeout");
  EXPECT_EQ(with([](auto& c) { c.retry_deadline_s = -1; }), "--retry-deadline");
  EXPECT_EQ(with([](auto& c) { c.max_output_tokens = 0; }), "--max-output-tokens");
  EXPECT_EQ(with([](auto& c) { c.instruction = "  \n"; }), "instruction");
  EXPECT_EQ(with([](auto&) {}), "(accepted)");
  EXPECT_FALSE(fs::exists(out)) << "validation wrote the run directory";
}

TEST(EpisodeSetup, EveryBadReferenceIsRefusedNamingItsOption) {
  const auto out = fresh("refused_refs");
  const auto files = fresh("refs_files");
  fs::create_directories(files);
  const auto base = noop_config(out);
  auto with = [&](auto change) {
    EpisodeConfig c = base;
    change(c);
    return refused_option(c);
  };
  const std::string missing = (files / "missing").string();
  for (const char* condition : {"human_video", "robot_video", "robot_video_action"}) {
    EXPECT_EQ(with([&](auto& c) { c.context = condition; }), "--demo") << condition;
    EXPECT_EQ(with([&](auto& c) { c.context = condition, c.demo = missing; }), "--demo");
  }
  EXPECT_EQ(with([&](auto& c) { c.context = "none", c.demo = missing; }), "--demo");
  EXPECT_EQ(with([&](auto& c) { c.context = "goal_image", c.demo = missing; }), "--demo");
  EXPECT_EQ(with([&](auto& c) { c.context = "none", c.history_from = missing; }), "--history-from");
  EXPECT_EQ(with([&](auto& c) { c.context = "self_history", c.history_from = missing; }),
            "--history-from");
  EXPECT_EQ(with([&](auto& c) { c.context = "none", c.operator_messages = files.string(); }),
            "--operator-messages");
  EXPECT_EQ(with([&](auto& c) { c.context = "hri", c.operator_messages = missing; }),
            "--operator-messages");
  EXPECT_EQ(with([&](auto& c) { c.context = "hri", c.operator_messages = files.string(); }),
            "--operator-messages");
  EXPECT_EQ(with([&](auto& c) { c.input = missing; }), "--input");
  const auto input = [&](const std::string& text) {
    std::ofstream(files / "task.json", std::ios::trunc) << text;
    return (files / "task.json").string();
  };
  std::ofstream(files / "goal.png") << "not an image";
  std::ofstream(files / "clip.mp4") << "raw video";
  EXPECT_EQ(with([&](auto& c) { c.input = input(R"({"goal_images": ["goal.png"]})"); }),
            "--input");  // --context none shows no goal image
  EXPECT_EQ(with([&](auto& c) {
              c.context = "goal_image", c.input = input(R"({"goal_images": ["goal.png"]})");
            }),
            "--input");  // not an image
  EXPECT_EQ(with([&](auto& c) {
              c.context = "robot_video",
              c.input = input(R"({"demonstrations": [{"video": "clip.mp4"}]})");
            }),
            "--input");  // raw videos are not prepared on the fly
  EXPECT_EQ(with([&](auto& c) { c.input = input(R"({"text": "extra", "instruction": "go"})"); }),
            "(accepted)");
  EXPECT_FALSE(fs::exists(out)) << "validation wrote the run directory";
  fs::remove_all(files);
}

TEST(EpisodeSetup, TheInputFilesInstructionTextAndGoalImagesBecomePinnedReferences) {
  const auto out = fresh("input");
  const auto files = fresh("input_files");
  fs::create_directories(files);
  perception::Image goal;
  goal.width = 40, goal.height = 30;
  goal.rgb.assign(40 * 30 * 3, 200);
  perception::write_png(goal, files / "goal.png");
  std::ofstream(files / "task.json") << R"({"instruction": "Make the T from the picture.",
    "text": ["The purple block is hidden.", "Work slowly."],
    "goal_images": [{"path": "goal.png", "caption": "The finished T:"}]})";
  auto c = noop_config(out);
  c.context = "goal_image";
  c.input = (files / "task.json").string();
  std::ostringstream operator_out;
  EpisodeSetup setup(validate(c), -1, operator_out);
  EXPECT_EQ(setup.config().instruction, "Make the T from the picture.");
  const auto refs = setup.options().references;
  ASSERT_EQ(refs.size(), 4u);
  EXPECT_EQ(refs[0].text, "Additional task information: The purple block is hidden.");
  EXPECT_EQ(refs[1].text, "Additional task information: Work slowly.");
  EXPECT_EQ(refs[2].text, "The finished T:");
  EXPECT_EQ(refs[3].kind, context::Block::Kind::image);
  EXPECT_EQ(refs[3].label, "goal_top");
  EXPECT_EQ(perception::decode_jpeg(refs[3].jpeg).width, 40);
  for (const auto& b : refs) EXPECT_TRUE(b.pinned);
  const auto protocol = setup.protocol_json()["references"];
  EXPECT_EQ(protocol["goal_images"][0]["origin"], "goal_images[0]");
  EXPECT_EQ(protocol["texts"], 2);
  EXPECT_EQ(protocol["image_count"], 1);
  // The command line's instruction wins over the file's.
  c.instruction = "Command line instruction.";
  EXPECT_EQ(validate(c).instruction, "Command line instruction.");
  fs::remove_all(files);
}

TEST(EpisodeSetup, ANonEmptyRunDirectoryIsRefusedBeforeTheEpisode) {
  const auto out = fresh("nonempty");
  fs::create_directories(out);
  std::ofstream(out / "keep.txt") << "earlier run";
  EXPECT_EQ(refused_option(noop_config(out)), "--out");
  fs::remove_all(out);
}

TEST(EpisodeSetup, TheHumanLabelIsTheOutcomeAndTheSimulatorsCheckIsKeptBesideIt) {
  const auto out = fresh("label");
  auto c = noop_config(out);
  c.label = "human";
  std::ostringstream operator_out;
  EpisodeSetup setup(validate(c), -1, operator_out);
  EpisodeResult r;
  r.model_outcome = ModelOutcome::done;
  r.decisions = 1;
  const auto yes = setup.final_status(r, std::string("y"));
  EXPECT_EQ(yes["outcome"], "success");
  EXPECT_EQ(yes["outcome_source"], "human");
  EXPECT_EQ(yes["model_outcome"], "done");
  // The scattered start is not the T: the simulator disagrees with the operator, and says so.
  const auto check = setup.task().check(*setup.simulator());
  ASSERT_TRUE(check.has_criterion);
  ASSERT_TRUE(yes.contains("simulator_check")) << yes.dump(1);
  EXPECT_EQ(yes["simulator_check"]["success"], false);
  EXPECT_EQ(yes["simulator_check"]["details"], check.details);
  const auto none = setup.final_status(r, std::nullopt);
  EXPECT_EQ(none["outcome"], "unlabeled");
  EXPECT_EQ(none["outcome_source"], "none");
  EXPECT_EQ(none["simulator_check"]["success"], false);
  EXPECT_FALSE(fs::exists(out));
}

TEST(EpisodeSetup, TheSimulatorLabelsAutomatically) {
  const auto out = fresh("auto");
  std::ostringstream operator_out;
  EpisodeSetup setup(validate(noop_config(out)), -1, operator_out);
  EpisodeResult r;
  r.model_outcome = ModelOutcome::fault;
  r.message = "boom";
  const auto s = setup.final_status(r, std::nullopt);
  EXPECT_EQ(s["outcome"], "failure");
  EXPECT_EQ(s["outcome_source"], "simulator");
  EXPECT_EQ(s["error"], "boom");
  EXPECT_EQ(s["model_outcome"], "fault");
  EXPECT_TRUE(s["task_check"].is_object());
}

TEST(EpisodeSetup, TheGoalImageContextPinsTheReferenceBeforeTheLiveObservations) {
  const auto out = fresh("goal");
  auto c = noop_config(out);
  c.context = "goal_image";
  std::ostringstream operator_out;
  EpisodeSetup setup(validate(c), -1, operator_out);
  const auto refs = setup.options().references;
  ASSERT_EQ(refs.size(), 2u);
  EXPECT_EQ(refs[1].kind, context::Block::Kind::image);
  EXPECT_EQ(refs[1].source, "goal");
  EXPECT_TRUE(refs[0].pinned && refs[1].pinned);
  EXPECT_EQ(setup.protocol_json()["references"]["condition"], "goal_image");
  EXPECT_EQ(setup.protocol_json()["context"], "goal_image");
  EXPECT_EQ(setup.config_json()["robot"], "yam");
}

TEST(ModelOutcome, EveryOutcomeHasItsWireNameAndBack) {
  for (auto o : {ModelOutcome::done, ModelOutcome::give_up, ModelOutcome::budget,
                 ModelOutcome::protocol_error, ModelOutcome::fault, ModelOutcome::safety_stop,
                 ModelOutcome::interrupted, ModelOutcome::replay_exhausted})
    EXPECT_EQ(parse_model_outcome(to_string(o)), o);
  EXPECT_EQ(to_string(ModelOutcome::give_up), "give_up");
  EXPECT_EQ(to_string(ModelOutcome::replay_exhausted), "replay_exhausted");
  EXPECT_FALSE(parse_model_outcome("crashed"));
}

}  // namespace
}  // namespace gptpolicy::agent
