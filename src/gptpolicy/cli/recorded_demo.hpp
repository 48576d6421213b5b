// A simulator recording (agent::record_demonstration) turned into a prepared demonstration:
// heuristic keyframes over its views (top first), its action log and stage notes; shared by
// `gptpolicy demo record` and the tasks' own references.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>

#include "gptpolicy/agent/demo_recording.hpp"
#include "gptpolicy/context/demo_preparation.hpp"

namespace gptpolicy::cli {

//! Writes out/demo.json and out/images/ in mode, aiming at rec.config.keyframes (0: the
//! selector's default). Throws context::DemoPreparationError.
context::DemoPreparationResult prepare_recording(const agent::DemoRecording& rec,
                                                 const std::string& robot_name,
                                                 context::DemoMode mode,
                                                 const std::filesystem::path& out,
                                                 std::ostream* progress);

}  // namespace gptpolicy::cli
