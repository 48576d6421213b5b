#include "gptpolicy/protocol/request.hpp"

#include <gtest/gtest.h>

#include <set>

#include "gptpolicy/geometry/rpy.hpp"

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

const ToolCatalog& bimanual() { return ToolCatalog::builtin(Embodiment::bimanual); }
const ToolCatalog& single() { return ToolCatalog::builtin(Embodiment::single); }

Rejection refuse(const std::string& text, const ToolCatalog& c = bimanual()) {
  auto r = normalize_reply(text, c);
  EXPECT_FALSE(r.has_value()) << text;
  // An accepted reply carries no real code, so it can never match an expected one.
  return r ? Rejection{static_cast<Reason>(-1), "accepted", ""} : r.error();
}

ToolCall accept(const std::string& text, const ToolCatalog& c = bimanual()) {
  auto r = normalize_reply(text, c);
  EXPECT_TRUE(r.has_value()) << text << "\n" << (r ? "" : r.error().message);
  return std::move(r).value();
}

const std::string kMoveTo =
    R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0.3, -0.1, 0.2, 1, 0, 0, 0]}}, "note": "approach the cube"}})";

TEST(Request, BareFencedAndStringEncodedArgumentsNormalizeToTheSameCall) {
  const json expected = accept(kMoveTo).to_json();
  EXPECT_EQ(accept("```json\n" + kMoveTo + "\n```").to_json(), expected);
  json encoded = json::parse(kMoveTo);
  encoded["arguments"] = encoded["arguments"].dump();
  EXPECT_EQ(accept(encoded.dump()).to_json(), expected);
  // Native tool calls (providers) go through the same path.
  auto native = normalize_call("move_to", json::parse(kMoveTo)["arguments"].dump(), bimanual());
  ASSERT_TRUE(native);
  EXPECT_EQ(native->to_json(), expected);
}

TEST(Request, MoveToBuildsTypedTargetsWithNullHolding) {
  const ToolCall call = accept(kMoveTo);
  ASSERT_TRUE(std::holds_alternative<MoveTo>(call.request));
  const auto& m = std::get<MoveTo>(call.request);
  ASSERT_EQ(m.target.size(), 2u);
  EXPECT_FALSE(m.target[0].has_value());
  ASSERT_TRUE(m.target[1].has_value());
  EXPECT_TRUE(m.target[1]->position.isApprox(Eigen::Vector3d(0.3, -0.1, 0.2)));
  EXPECT_EQ(m.note, "approach the cube");
}

TEST(Request, QuaternionsAreNormalizedInTheNormalizedCall) {
  const ToolCall call = accept(
      R"({"name": "move_to", "arguments": {"target": {"left": {"pose_xyzquat": [0, 0, 0.2, 0, 0, 0, 3]}, "right": null}, "note": "n"}})");
  EXPECT_EQ(call.arguments["target"]["left"]["pose_xyzquat"], json({0, 0, 0.2, 0, 0, 0, 1.0}));
}

TEST(Request, XyzrpyPosesAreConvertedToXyzquat) {
  const ToolCall call = accept(
      R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzrpy": [0.3, 0, 0.2, 3.141592653589793, 0, 0]}}, "note": "n"}})");
  const json& pose = call.arguments["target"]["right"];
  EXPECT_FALSE(pose.contains("pose_xyzrpy"));
  ASSERT_EQ(pose["pose_xyzquat"].size(), 7u);
  EXPECT_NEAR(std::abs(pose["pose_xyzquat"][3].get<double>()), 1.0, 1e-12);
  EXPECT_EQ(
      refuse(
          R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzrpy": [0, 0, 0, 0, 0]}}, "note": "n"}})")
          .reason,
      Reason::wrong_length);
  EXPECT_EQ(
      refuse(
          R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzrpy": [0, 0, 0, 0, 0, 0], "pose_xyzquat": [0, 0, 0, 0, 0, 0, 1]}}, "note": "n"}})")
          .reason,
      Reason::conflicting_fields);
}

TEST(Request, EveryReasonCodeIsReachableFromAReply) {
  struct Case {
    std::string text;
    Reason reason;
  };
  const std::vector<Case> cases = {
      {R"({"name": "fly", "arguments": {}})", Reason::unknown_tool},
      {R"({"name": "done", "arguments": {"summary": "x", "hindsight": "y"})",
       Reason::malformed_json},
      {R"({"name": "done"} {"name": "done"})", Reason::multiple_objects},
      {R"(I will finish. {"name": "done", "arguments": {"summary": "x", "hindsight": ""}})",
       Reason::text_outside_object},
      {R"({"name": "done", "arguments": {"summary": "x"}})", Reason::missing_field},
      {R"({"arguments": {}})", Reason::missing_field},
      {R"({"name": "done", "arguments": {"summary": "x", "hindsight": "", "extra": 1}})",
       Reason::unexpected_field},
      {R"({"name": "done", "arguments": {}, "thought": "hm"})", Reason::unexpected_field},
      {R"({"name": "done", "arguments": {"summary": 3, "hindsight": ""}})", Reason::wrong_type},
      {R"({"name": 7, "arguments": {}})", Reason::wrong_type},
      {R"({"name": "done", "arguments": []})", Reason::wrong_type},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0, 0, NaN, 0, 0, 0, 1]}}, "note": "n"}})",
       Reason::non_finite},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0, 0, 1e999, 0, 0, 0, 1]}}, "note": "n"}})",
       Reason::non_finite},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0, 0, 0, 0, 0, 0, 0]}}, "note": "n"}})",
       Reason::zero_quaternion},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0, 0, 0, 0, 0, 1]}}, "note": "n"}})",
       Reason::wrong_length},
      {R"({"name": "set_gripper", "arguments": {"positions": {"left": 1.5, "right": null}, "note": "n"}})",
       Reason::out_of_range},
      {R"({"name": "set_gripper", "arguments": {"positions": {"left": -0.1, "right": null}, "note": "n"}})",
       Reason::out_of_range},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzquat": [0, 0, 0, 0, 0, 0, 1]}}, "note": "   "}})",
       Reason::empty_note},
      {R"({"name": "done", "arguments": {"summary": "", "hindsight": ""}})", Reason::empty_note},
      {R"({"name": "give_up", "arguments": {"reason": " ", "hindsight": ""}})", Reason::empty_note},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": null}, "note": "n"}})",
       Reason::empty_motion},
      {R"({"name": "move_eef_chunk", "arguments": {"poses": [{"left": null, "right": null}], "note": "n"}})",
       Reason::empty_motion},
      {R"({"name": "set_gripper", "arguments": {"positions": {"left": null, "right": null}, "note": "n"}})",
       Reason::empty_motion},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": null, "middle": null}, "note": "n"}})",
       Reason::unknown_arm},
      {R"({"name": "set_gripper", "arguments": {"positions": {"Left": 1, "right": null}, "note": "n"}})",
       Reason::unknown_arm},
      {R"({"name": "move_eef_chunk", "arguments": {"poses": [], "note": "n"}})",
       Reason::wrong_length},
      {R"({"name": "locate_point", "arguments": {"camera": "side", "pixel_xy": [1, 2], "note": "n"}})",
       Reason::out_of_range},
      {R"({"name": "locate_point", "arguments": {"camera": "top", "pixel_xy": [-1, 2], "note": "n"}})",
       Reason::out_of_range},
      {R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [1, 2], "reference_step": 2, "note": "n"}})",
       Reason::missing_field},
      {R"({"name": "done", "arguments": "{\"summary\": \"x\""})", Reason::malformed_json},
      {R"({"name": "move_to", "arguments": {"target": {"left": null, "right": {"pose_xyzrpy": [0, 0, 0, 0, 0, 0], "pose_xyzquat": [0, 0, 0, 0, 0, 0, 1]}}, "note": "n"}})",
       Reason::conflicting_fields},
      {R"({"name": "done", "arguments": {"summary": ")" +
           std::string(ReplyLimits{}.max_bytes, 'a') + R"(", "hindsight": ""}})",
       Reason::too_large},
      {std::string(100, '[') + std::string(100, ']'), Reason::too_deep},
      {R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [1, 2], "reference_step": 3000000000, "reference_pixel_xy": [1, 2], "note": "n"}})",
       Reason::out_of_range},
  };
  std::set<Reason> reached;
  for (const auto& c : cases) {
    const Rejection r = refuse(c.text);
    EXPECT_EQ(to_string(r.reason), to_string(c.reason)) << c.text.substr(0, 300) << "\n"
                                                        << r.message;
    EXPECT_FALSE(r.message.empty());
    reached.insert(r.reason);
  }
  // The codes protocol/ never produces; each is produced where named (and tested there).
  const std::set<Reason> produced_elsewhere = {
      Reason::motion_not_executed,  // agent/executor.cpp: the planner refused a valid request
      Reason::completion_rejected,  // agent/episode.cpp: the completion review said not done
      Reason::provider_error,       // not produced by any code today (see docs/protocol.md)
      Reason::human_in_workspace,   // agent/executor.cpp: a hand in the workspace, nothing moved
      Reason::no_such_observation,  // agent/executor.cpp: locate_point with an unseen step/camera
      Reason::one_arm_per_call,     // agent/executor.cpp: both arms on a one-arm-per-call robot
  };
  for (Reason r : all_reasons())
    EXPECT_NE(reached.count(r), produced_elsewhere.count(r))
        << to_string(r) << ": reachable from a reply xor listed as produced elsewhere";
}

TEST(Request, RejectionMessagesTellTheModelWhatToFix) {
  const Rejection r =
      refuse(R"({"name": "move_to", "arguments": {"target": {"right": null}, "note": "n"}})");
  EXPECT_EQ(r.reason, Reason::missing_field);
  EXPECT_EQ(r.field, "arguments.target.left");
  EXPECT_NE(r.message.find("null"), std::string::npos) << r.message;
  const Rejection u = refuse(R"({"name": "grab", "arguments": {}})");
  EXPECT_NE(u.message.find("move_to"), std::string::npos) << u.message;
}

TEST(Request, ChunkAndCheckPathKeepEveryWaypointInOrder) {
  const ToolCall chunk = accept(
      R"({"name": "move_eef_chunk", "arguments": {"poses": [
        {"left": {"pose_xyzquat": [0.1, 0, 0.2, 1, 0, 0, 0]}, "right": null},
        {"left": null, "right": {"pose_xyzquat": [0.2, 0, 0.2, 1, 0, 0, 0]}},
        {"left": {"pose_xyzquat": [0.3, 0, 0.2, 1, 0, 0, 0]}, "right": null}], "note": "clear path"}})");
  const auto& m = std::get<MoveEefChunk>(chunk.request);
  ASSERT_EQ(m.poses.size(), 3u);
  EXPECT_NEAR(m.poses[0][0]->position.x(), 0.1, 1e-15);
  EXPECT_FALSE(m.poses[1][0].has_value());
  EXPECT_NEAR(m.poses[2][0]->position.x(), 0.3, 1e-15);
  const ToolCall check = accept(
      R"({"name": "check_path", "arguments": {"poses": [{"left": null, "right": {"pose_xyzquat": [0.2, 0, 0.2, 1, 0, 0, 0]}}], "note": "test"}})");
  EXPECT_TRUE(std::holds_alternative<CheckPath>(check.request));
}

TEST(Request, GripperLocateDoneAndGiveUp) {
  const auto g = std::get<SetGripper>(
      accept(
          R"({"name": "set_gripper", "arguments": {"positions": {"left": null, "right": 0}, "note": "close"}})")
          .request);
  EXPECT_FALSE(g.openings[0].has_value());
  EXPECT_DOUBLE_EQ(*g.openings[1], 0.0);
  const auto l = std::get<LocatePoint>(
      accept(
          R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [320, 240], "reference_step": 3, "reference_pixel_xy": [300.5, 200], "note": "cube corner"}})")
          .request);
  EXPECT_EQ(l.camera, "left");
  EXPECT_EQ(*l.reference_step, 3);
  EXPECT_DOUBLE_EQ(l.reference_pixel_xy->x(), 300.5);
  EXPECT_FALSE(l.reference_camera);
  // The other wrist camera at this step: no step, a camera.
  const auto both = std::get<LocatePoint>(
      accept(
          R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [320, 240], "reference_camera": "right", "reference_pixel_xy": [300, 250], "note": "both wrists"}})")
          .request);
  EXPECT_FALSE(both.reference_step);
  EXPECT_EQ(*both.reference_camera, "right");
  EXPECT_DOUBLE_EQ(both.reference_pixel_xy->y(), 250.0);
  const auto no_pixel = normalize_reply(
      R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [1, 2], "reference_camera": "right", "note": "n"}})",
      ToolCatalog::builtin(Embodiment::bimanual));
  ASSERT_FALSE(no_pixel);
  EXPECT_EQ(no_pixel.error().reason, Reason::missing_field);
  EXPECT_EQ(no_pixel.error().field, "arguments.reference_pixel_xy");
  const auto no_ref = normalize_reply(
      R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [1, 2], "reference_pixel_xy": [3, 4], "note": "n"}})",
      ToolCatalog::builtin(Embodiment::bimanual));
  ASSERT_FALSE(no_ref);
  EXPECT_EQ(no_ref.error().reason, Reason::missing_field);
  EXPECT_TRUE(std::holds_alternative<Done>(
      accept(
          R"({"name": "done", "arguments": {"summary": "all blocks in place", "hindsight": ""}})")
          .request));
  EXPECT_TRUE(std::holds_alternative<GiveUp>(
      accept(R"({"name": "give_up", "arguments": {"reason": "unreachable", "hindsight": "h"}})")
          .request));
}

TEST(Request, HugeOrFractionalReferenceStepsAreOutOfRangeNotCastToInt) {
  auto with_step = [](const std::string& step) {
    return R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [1, 2], "reference_step": )" +
           step + R"(, "reference_pixel_xy": [1, 2], "note": "n"}})";
  };
  for (const std::string bad : {"3000000000", "2147483648", "1000001", "-1", "-3000000000",
                                "18446744073709551615", "1e300", "3e9", "-1e300"}) {
    const Rejection r = refuse(with_step(bad));
    EXPECT_EQ(to_string(r.reason), "out_of_range") << bad << ": " << r.message;
    EXPECT_EQ(r.field, "arguments.reference_step") << bad;
  }
  EXPECT_EQ(refuse(with_step("2.5")).reason, Reason::wrong_type);
  EXPECT_EQ(*std::get<LocatePoint>(accept(with_step("1000000")).request).reference_step, 1000000);
  EXPECT_EQ(*std::get<LocatePoint>(accept(with_step("7.0")).request).reference_step, 7);
  EXPECT_EQ(*std::get<LocatePoint>(accept(with_step("0")).request).reference_step, 0);
}

TEST(Request, SingleArmEmbodimentUsesBarePosesAndOneGripper) {
  const auto m = std::get<MoveTo>(
      accept(
          R"({"name": "move_to", "arguments": {"target": {"pose_xyzquat": [0.3, 0, 0.2, 1, 0, 0, 0]}, "note": "n"}})",
          single())
          .request);
  ASSERT_EQ(m.target.size(), 1u);
  EXPECT_TRUE(m.target[0].has_value());
  EXPECT_EQ(
      refuse(R"({"name": "move_to", "arguments": {"target": null, "note": "n"}})", single()).reason,
      Reason::wrong_type);
  EXPECT_EQ(refuse(kMoveTo, single()).reason, Reason::unexpected_field);
  const auto g = std::get<SetGripper>(
      accept(R"({"name": "set_gripper", "arguments": {"gripper": 0.5, "note": "n"}})", single())
          .request);
  EXPECT_DOUBLE_EQ(*g.openings[0], 0.5);
  EXPECT_EQ(
      refuse(
          R"({"name": "locate_point", "arguments": {"camera": "left", "pixel_xy": [1, 2], "note": "n"}})",
          single())
          .reason,
      Reason::out_of_range);
}

TEST(Request, StringEncodedArgumentsWithFencesOrProseAreRefused) {
  json j = {{"name", "done"}, {"arguments", "ok: {\"summary\": \"x\", \"hindsight\": \"\"}"}};
  const Rejection r = refuse(j.dump());
  EXPECT_EQ(r.reason, Reason::text_outside_object);
  EXPECT_EQ(r.field, "arguments");
}

}  // namespace
}  // namespace gptpolicy::protocol
