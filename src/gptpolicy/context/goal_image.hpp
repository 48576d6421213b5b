// The goal-image context condition (paper F4): the task instruction, then the task's target
// layout as a pinned reference, then the live observation. A reference, never the live scene.
#pragma once

#include <string>
#include <vector>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {

//! The caption and the goal image (label "goal_top", source "goal"), both pinned.
std::vector<Block> goal_image_reference(const perception::Image& goal, int jpeg_quality = 85);

//! Whether the references hold a goal image (an image block of source "goal").
bool has_goal_image(const std::vector<Block>& references);

//! The reference blocks in the order the model sees them: with a goal image, F4's pinned
//! "instruction:" block first, then the references; otherwise the references unchanged.
std::vector<Block> reference_blocks(const std::string& instruction, std::vector<Block> references);

}  // namespace gptpolicy::context
