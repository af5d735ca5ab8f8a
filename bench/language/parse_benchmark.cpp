// Parse latency of the deterministic parser (issue 5: "answers in microseconds").
#include <benchmark/benchmark.h>

#include "pace/language/parser.h"

namespace {

void Run(benchmark::State& state, const char* text) {
  const auto parser = pace::language::InstructionParser::Create(pace::language::ParserConfig{});
  for (auto _ : state) {
    auto r = parser->Parse(text);
    benchmark::DoNotOptimize(r);
  }
  state.SetLabel(text);
}

void BM_ParseShorthand(benchmark::State& s) { Run(s, "left 4"); }
void BM_ParsePaceNote(benchmark::State& s) { Run(s, "Left 4 tightens 3 over crest, 100"); }
void BM_ParseEnglish(benchmark::State& s) { Run(s, "take the second left after about twelve metres"); }
void BM_ParseThreeNotes(benchmark::State& s) {
  Run(s, "100 left 4 tightens 3 into hairpin right, don't cut, 50, caution square left long");
}
void BM_ParseError(benchmark::State& s) { Run(s, "swing wide round the tree"); }

BENCHMARK(BM_ParseShorthand);
BENCHMARK(BM_ParsePaceNote);
BENCHMARK(BM_ParseEnglish);
BENCHMARK(BM_ParseThreeNotes);
BENCHMARK(BM_ParseError);

}  // namespace

BENCHMARK_MAIN();
