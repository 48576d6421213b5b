#include "gptpolicy/sim/human_demonstrator.hpp"

#include <stdexcept>

// Scaffold of the interface commit: the human-demonstrator helper replaces this file.
namespace gptpolicy::sim {

std::string human_hand_xml(const std::vector<std::string>&) {
  throw std::logic_error("human_hand_xml: not built yet");
}

HumanDemoResult render_human_demo(const Task&, const robot::RobotProfile&, const HumanDemoOptions&,
                                  const std::filesystem::path&) {
  throw std::logic_error("render_human_demo: not built yet");
}

}  // namespace gptpolicy::sim
