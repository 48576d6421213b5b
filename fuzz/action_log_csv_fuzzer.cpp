// Any byte string as a CSV action log (see action_log_fuzzer.hpp for the invariants).
#include "action_log_fuzzer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return fuzz_action_log(data, size, gptpolicy::context::parse_action_log_csv);
}
