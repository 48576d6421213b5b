// A fresh, empty path under the system's temporary directory, unique to this test process.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace gptpolicy::test {

inline std::filesystem::path fresh_temp_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("gptpolicy_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

}  // namespace gptpolicy::test
