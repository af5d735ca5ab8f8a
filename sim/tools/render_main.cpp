// pace-render — draws a world with its path, a robot, Level-1 / Level-2 and the oracle's subgoals as PNG.
//
//   pace-render --world data/tiny/worlds/000003.json --at 0.4 --out scene.png
//   pace-render --seed 7 --id 3 --at 0.4 --out scene.png          # generate the world instead
//   pace-render --seed 900001 --link-diameter 6 --id 600006 --pose -5.7,-1.3,3.0   # pace-eval-nav's
//   gen900001/6-6
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "pace/core/version.h"
#include "pace/sim/level2.h"
#include "pace/sim/lidar.h"
#include "pace/sim/oracle.h"
#include "pace/sim/render.h"
#include "pace/sim/ros_map.h"
#include "pace/sim/world_generator.h"

int main(int argc, char** argv) {
  CLI::App app{"Render a PaceForecaster world, path, robot, Level-1/Level-2 and subgoals to PNG"};
  app.set_version_flag("--version", pace::kVersionString);
  std::string world_file, ros_yaml, out = "scene.png", pose_text;
  uint64_t seed = 1;
  int64_t id = 0;
  double at = 0.3;
  int augment = 3;
  pace::sim::RenderOptions options;
  pace::sim::LidarConfig lidar;
  pace::sim::GeneratorConfig gen;
  app.add_option("--world", world_file, "world JSON file (pace.world)");
  app.add_option("--ros-map", ros_yaml, "ROS map_server YAML to import instead");
  app.add_option("--seed", seed, "generate: master seed")->capture_default_str();
  app.add_option("--id", id, "generate: world id")->capture_default_str();
  int link_diameter = 0;
  app.add_option("--link-diameter", link_diameter,
                 "generate: this link diameter only (0: the generator's range). pace-eval-nav's world "
                 "genS/L-K is --seed S --link-diameter L --id L*100000+K")
      ->capture_default_str();
  app.add_option("--at", at, "robot at this fraction of the path length")->capture_default_str();
  app.add_option("--pose", pose_text, "robot pose \"x,y,theta\" (overrides --at)");
  app.add_option("--augment", augment, "number of augmented subgoals to draw")->capture_default_str();
  app.add_option("--ppm", options.pixels_per_meter, "pixels per metre")->capture_default_str();
  app.add_option("--out", out, "PNG file")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  pace::Pose2D pose;
  if (!pose_text.empty()) {
    char c1, c2;
    std::istringstream in(pose_text);
    if (!(in >> pose.x >> c1 >> pose.y >> c2 >> pose.theta)) {
      spdlog::error("--pose must be x,y,theta");
      return 1;
    }
  }
  pace::sim::World world;
  pace::sim::Path path;
  if (!world_file.empty() || !ros_yaml.empty()) {
    // A ROS map keeps the free region that holds the robot when --pose is given.
    pace::sim::RosMapOptions ros_options;
    if (!pose_text.empty()) ros_options.start = pose.position();
    std::vector<std::string> warnings;
    auto w = world_file.empty() ? pace::sim::ImportRosMap(ros_yaml, ros_options, &warnings)
                                : pace::sim::LoadWorldJson(world_file);
    for (const std::string& m : warnings) spdlog::warn("{}", m);
    if (!w.ok()) {
      spdlog::error("{}", w.status().ToString());
      return 1;
    }
    world = *w;
    auto p = pace::sim::MissionPath(world, gen.planner);
    if (!p.ok()) {
      spdlog::error("{}", p.status().ToString());
      return 1;
    }
    path = *std::move(p);
  } else {
    if (link_diameter > 0) gen.min_link_diameter = gen.max_link_diameter = link_diameter;
    auto g = pace::sim::GenerateWorld(gen, seed, id);
    if (!g.ok()) {
      spdlog::error("{}", g.status().ToString());
      return 1;
    }
    spdlog::info("generated world {} (link diameter {}, {} attempts)", id, g->link_diameter, g->attempts);
    world = g->world;
    path = g->plan.path;
  }
  if (pose_text.empty()) {
    const double s = at * path.length();
    const Eigen::Vector2d p = path.PointAt(s);
    pose = {p.x(), p.y(), path.HeadingAt(s)};
  }
  const pace::OccupancyGrid l1 = pace::sim::SimulateLevel1(world, pose, lidar);
  const pace::sim::Level2Config l2c;
  const pace::OccupancyGrid l2 = pace::sim::ComputeLevel2(world, pose, l1, lidar, l2c);
  const pace::sim::OracleConfig oc;
  const pace::sim::PathTurns turns = pace::sim::DetectTurns(path, oc);
  auto oracle = pace::sim::RunOracle(path, turns, pose, l1, l2, oc);
  if (!oracle.ok()) {
    spdlog::error("{}", oracle.status().ToString());
    return 1;
  }
  pace::sim::RenderScene scene;
  scene.world = &world;
  scene.path = &path;
  scene.robot = pose;
  scene.level1 = &l1;
  scene.level2 = &l2;
  scene.g1 = oracle->g1_world;
  scene.g2 = oracle->g2_world;
  for (int a = 0; a < augment; ++a) {
    pace::sim::Rng rng(pace::sim::StreamSeed(seed, static_cast<uint64_t>(id), 0, 0x52454E44ull + a));
    if (auto g = pace::sim::AugmentSubgoal(l2, oracle->g2, rng, oc))
      scene.augmented.push_back(pose.ToWorld(*g));
  }
  for (const auto& f : pace::sim::FrontierPoints(
           world, pace::sim::CastScan(world, pose.position(), pose.theta, lidar), lidar, l2c)) {
    scene.frontier.push_back(f.p);
  }
  const pace::Status s = pace::sim::RenderPng(scene, options, out);
  if (!s.ok()) {
    spdlog::error("{}", s.ToString());
    return 1;
  }
  std::string ins;
  for (const auto& i : oracle->instructions) ins += (ins.empty() ? "" : ", ") + pace::ToString(i);
  spdlog::info(
      "wrote {}: robot ({:.2f}, {:.2f}, {:.2f}), progress {:.1f}/{:.1f} m, G1 at s={:.1f}, G2 at s={:.1f}; "
      "{}",
      out, pose.x, pose.y, pose.theta, oracle->progress_s, path.length(), oracle->g1_s, oracle->g2_s, ins);
  return 0;
}
