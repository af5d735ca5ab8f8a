// libFuzzer target: arbitrary bytes as a pace.world JSON file, read by the real entry point
// sim::LoadWorldJson (from a scratch file), as pace-robot, pace-oracle, pace-render and pace-eval-nav read
// one. A rejection must be INVALID_ARGUMENT with a message; an accepted world must survive its own round
// trip (WorldToJson, then WorldFromJson gives the same rings and the same text) and answer queries. Built
// and run by tests/fuzz/run_fuzz.sh world; seeds are the worlds of tests/sim/world_test.cpp.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_support.h"
#include "pace/sim/world.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pace;
  const std::string path = fuzz::WriteScratch("world.json", fuzz::AsText(data, size));
  StatusOr<sim::World> w = sim::LoadWorldJson(path);
  if (!w.ok()) {
    fuzz::ExpectRejected(w.status(), "LoadWorldJson");
    return 0;
  }
  const std::string text = sim::WorldToJson(*w);
  StatusOr<sim::World> back = sim::WorldFromJson(text, "round trip");
  if (!back.ok()) fuzz::Fail("an accepted world does not read back: " + back.status().ToString());
  if (back->outer() != w->outer() || back->holes() != w->holes() || back->name() != w->name()) {
    fuzz::Fail("the round trip changes the world");
  }
  if (sim::WorldToJson(*back) != text) fuzz::Fail("the round trip changes the text");
  const Eigen::Vector2d mid = 0.5 * (w->min_corner() + w->max_corner());
  (void)w->Contains(mid);
  (void)w->DistanceToBoundary(mid);
  (void)w->RayCast(mid, Eigen::Vector2d(1.0, 0.0));
  return 0;
}
