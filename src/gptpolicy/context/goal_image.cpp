#include "gptpolicy/context/goal_image.hpp"

#include <algorithm>

namespace gptpolicy::context {

std::vector<Block> goal_image_reference(const perception::Image& goal, int jpeg_quality) {
  std::vector<Block> blocks;
  auto caption = Block::make_text(
      "Target image of the desired final arrangement: the outcome to reach, not a trajectory "
      "and not the live scene (the live images follow the observation below).",
      true);
  caption.source = "goal";
  blocks.push_back(std::move(caption));
  blocks.push_back(Block::make_image(perception::encode_jpeg(goal, jpeg_quality), "goal_top",
                                     "goal", "top", true, goal.width, goal.height));
  return blocks;
}

bool has_goal_image(const std::vector<Block>& references) {
  return std::any_of(references.begin(), references.end(), [](const Block& b) {
    return b.kind == Block::Kind::image && b.source == "goal";
  });
}

std::vector<Block> reference_blocks(const std::string& instruction, std::vector<Block> references) {
  if (!has_goal_image(references)) return references;
  auto first = Block::make_text("instruction:\n" + instruction, true);
  first.source = "goal";
  references.insert(references.begin(), std::move(first));
  return references;
}

}  // namespace gptpolicy::context
