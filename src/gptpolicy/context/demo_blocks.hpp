// The demonstration as the model sees it (paper cards F2, F3a, F3b with P2): provider-neutral,
// pinned text and image blocks, source "demonstration", images labelled image_N.
#pragma once

#include <vector>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/context/demonstration.hpp"

namespace gptpolicy::context {

//! F2 human video: "Historical human demonstration, t=<t>s" before each image, then
//! "End historical demonstration." and "Use the live scene for the current task.".
std::vector<Block> human_video_blocks(const Demonstration& demo);

//! F2 robot video (mode video: every numeric state and action field removed, whatever the demo
//! holds) or F2 + F3a/F3b (video_action), framed by P2's text for that mode. Throws DemoError
//! for an image that cannot be read and for video_action without any recorded state or action.
std::vector<Block> robot_demo_blocks(const Demonstration& demo, DemoMode mode);

}  // namespace gptpolicy::context
