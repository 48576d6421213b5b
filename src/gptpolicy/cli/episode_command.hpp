// What `run` and `mcp` share: the episode options and the episode from set-up to a finished
// run directory.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>

#include "gptpolicy/agent/episode_setup.hpp"

namespace gptpolicy::cli {

//! --task, --seed, --context, --robot, budgets, --out, video, --return-home, --stop-on-success,
//! the context inputs (--demo, --input, --history-from, --operator-messages) and --think-time,
//! --tools, --sim-depth.
void add_episode_options(CLI::App* cmd, const std::shared_ptr<agent::EpisodeConfig>& o);

struct EpisodeHooks {
  //! After set-up, before anything is written; false ends without a run directory.
  std::function<bool(agent::EpisodeSetup&)> prepare;
  //! After the record is finished (status, videos, viewer): the result and the last feedback.
  std::function<void(const agent::EpisodeResult&, const nlohmann::json&)> ended;
  std::ostream* summary = nullptr;  //!< where the closing summary goes (default stdout)
};

//! With --robot-url: the server's task, seed and robot where the command line gave none.
void take_server_defaults(const CLI::App& cmd, agent::EpisodeConfig& o);

//! One episode: validate, set up, record, run, finish. 0 whenever the episode reached an end.
int run_episode(const agent::EpisodeConfig& config, const EpisodeHooks& hooks = {});

}  // namespace gptpolicy::cli
