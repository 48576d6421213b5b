#include "gptpolicy/context/goal_image.hpp"

namespace gptpolicy::context {

std::vector<Block> goal_image_reference(const perception::Image& goal, int jpeg_quality) {
  std::vector<Block> blocks;
  blocks.push_back(Block::make_text(
      "Target image of the desired final arrangement (a reference, not the live scene):", true));
  blocks.push_back(Block::make_image(perception::encode_jpeg(goal, jpeg_quality), "goal_top",
                                     "goal", "top", true, goal.width, goal.height));
  return blocks;
}

}  // namespace gptpolicy::context
