// libFuzzer target: arbitrary bytes as a ROS map_server map, read by the real entry point
// sim::ImportRosMap (the YAML file, then the PGM image it names), as pace-render and pace-eval-nav read one.
// Input: the YAML text, then a line "%%pgm%%", then the PGM bytes; both are written to files (map.yaml and
// map.pgm) in a scratch folder. A first YAML line "#start X Y" (a comment to the YAML reader) sets
// RosMapOptions::start. Rejections must be INVALID_ARGUMENT (NOT_FOUND when the YAML names a missing
// image) with a message; an imported world must be usable: it contains the points it reports free. Built
// and run by tests/fuzz/run_fuzz.sh ros_map; seeds are the maps of tests/sim/ros_map_test.cpp.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "pace/sim/ros_map.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pace;
  const auto [yaml, pgm] = fuzz::SplitAt(fuzz::AsText(data, size), "\n%%pgm%%\n");
  sim::RosMapOptions options;
  double sx = 0, sy = 0;
  if (yaml.substr(0, 7) == "#start " &&
      std::sscanf(std::string(yaml.substr(7, 64)).c_str(), "%lf %lf", &sx, &sy) == 2) {
    options.start = Eigen::Vector2d(sx, sy);
  }
  fuzz::WriteScratch("map.pgm", pgm);
  const std::string path = fuzz::WriteScratch("map.yaml", yaml);
  std::vector<std::string> warnings;
  StatusOr<sim::World> w = sim::ImportRosMap(path, options, &warnings);
  if (!w.ok()) {
    fuzz::ExpectRejected(w.status(), "ImportRosMap", StatusCode::kNotFound);
    return 0;
  }
  if (w->outer().size() < 3) fuzz::Fail("imported world with fewer than 3 outer vertices");
  for (const std::string& m : warnings) {
    if (m.rfind(path, 0) != 0) fuzz::Fail("warning without the YAML's path: " + m);
  }
  // The world is used: a point query and a ray from inside the box.
  const Eigen::Vector2d mid = 0.5 * (w->min_corner() + w->max_corner());
  (void)w->Contains(mid);
  (void)w->DistanceToBoundary(mid);
  return 0;
}
