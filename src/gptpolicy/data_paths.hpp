// Where data files live: $GPTPOLICY_ASSETS / $GPTPOLICY_CONFIGS, else the source tree's folders.
#pragma once

#include <cstdlib>
#include <filesystem>

namespace gptpolicy {

inline std::filesystem::path asset_dir() {
  if (const char* env = std::getenv("GPTPOLICY_ASSETS"); env && *env) return env;
  return GPTPOLICY_ASSET_DIR;
}

inline std::filesystem::path config_dir() {
  if (const char* env = std::getenv("GPTPOLICY_CONFIGS"); env && *env) return env;
  return GPTPOLICY_CONFIG_DIR;
}

}  // namespace gptpolicy
