// An episode observer that drops every report: for tests whose figure is the scene after the
// episode, not the run record.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/agent/episode.hpp"

namespace gptpolicy::test {

struct NullObserver : agent::EpisodeObserver {
  void event(nlohmann::json) override {}
  void frame(int, const std::string&, const std::vector<std::uint8_t>&,
             agent::FrameSource) override {}
  void progress(const nlohmann::json&) override {}
  void usage(const nlohmann::json&) override {}
};

}  // namespace gptpolicy::test
