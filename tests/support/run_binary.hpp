// Runs the gptpolicy binary with arguments and stdin, capturing its exit code and output.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace gptpolicy::testing {

struct CommandResult {
  int exit_code;
  std::string out;
};

//! A file in the temporary folder holding text, named per process.
inline std::filesystem::path temp_file(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("gptpolicy_cli_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

//! A shell command's exit code and standard output.
inline CommandResult run_command(const std::string& cmd) {
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return {127, "popen failed: " + cmd};
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128, out};
}

//! `gptpolicy ARGS < input`; with_stderr adds standard error to the output.
inline CommandResult run_binary(const std::string& args, const std::string& input = "",
                                bool with_stderr = false) {
  const auto in = temp_file("stdin", input);
  auto result = run_command(std::string(GPTPOLICY_BINARY) + " " + args + " < " + in.string() +
                            (with_stderr ? " 2>&1" : ""));
  std::filesystem::remove(in);
  return result;
}

}  // namespace gptpolicy::testing
