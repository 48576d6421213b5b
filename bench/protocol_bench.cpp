#include <benchmark/benchmark.h>

#include "gptpolicy/protocol/request.hpp"

namespace {

using namespace gptpolicy::protocol;

void BM_NormalizeMoveEefChunk(benchmark::State& state) {
  const auto& catalog = ToolCatalog::builtin(Embodiment::bimanual);
  std::string text = R"({"name": "move_eef_chunk", "arguments": {"poses": [)";
  for (int i = 0; i < 8; ++i)
    text += std::string(i ? "," : "") +
            R"({"left": {"pose_xyzquat": [0.3, 0.1, 0.2, 1, 0, 0, 0]}, "right": {"pose_xyzrpy": [0.3, -0.1, 0.2, 3.14159, 0, 0.2]}})";
  text += R"(], "note": "clear path over the table"}})";
  for (auto _ : state) benchmark::DoNotOptimize(normalize_reply(text, catalog));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * text.size()));
}
BENCHMARK(BM_NormalizeMoveEefChunk);

void BM_RefuseDeeplyNested1MiB(benchmark::State& state) {
  const auto& catalog = ToolCatalog::builtin(Embodiment::bimanual);
  const std::string text = "{\"a\": " + std::string((1 << 20) - 8, '[');
  for (auto _ : state) benchmark::DoNotOptimize(normalize_reply(text, catalog));
}
BENCHMARK(BM_RefuseDeeplyNested1MiB);

}  // namespace
