// The tool calls every scripted oracle sends are replies the protocol accepts, as a model's are.
#include "gptpolicy/sim/oracle_calls.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/protocol/request.hpp"

namespace gptpolicy::sim {
namespace {

TEST(OracleCalls, EveryCallIsAcceptedByTheProtocol) {
  const auto& catalog = protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual);
  const std::vector<std::string> arms = {"left", "right"};
  const std::vector<std::pair<std::string, std::string>> calls = {
      {"move_to", single_arm_move_call(arms, 0, {{0.3, 0.0, 0.1, 0.2}}, "approach")},
      {"move_eef_chunk",
       single_arm_move_call(arms, 1, {{0.3, 0.0, 0.1, 0.0}, {0.3, 0.0, 0.05, 0.0}}, "descend")},
      {"set_gripper", single_arm_gripper_call(arms, 1, 0.2, "close")},
      {"locate_point", wait_call("waiting for the human")},
      {"done", done_call("the blocks are in place", "")},
      {"give_up", give_up_call("the gripper kept missing")},
      {"give_up", give_up_call("the gripper kept missing", "grip lower")},
  };
  for (const auto& [tool, text] : calls) {
    const auto call = protocol::normalize_reply(text, catalog);
    ASSERT_TRUE(call.has_value()) << text << "\n" << call.error().message;
    EXPECT_EQ(call->name, tool);
  }
}

}  // namespace
}  // namespace gptpolicy::sim
