// The goal-image context condition: the task's target layout as a pinned reference shown
// before the live observations (a reference, never the live scene).
#pragma once

#include <vector>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {

//! The caption and the goal image (label "goal_top", source "goal"), both pinned.
std::vector<Block> goal_image_reference(const perception::Image& goal, int jpeg_quality = 85);

}  // namespace gptpolicy::context
