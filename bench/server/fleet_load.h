// pace-load --robots N: the Fleet load. N simulated robots, each on its own connection with one
// Fleet.Connect stream, send observations at --robot-rate Hz for --seconds and read the forecasts back.
// No planner or LiDAR runs here: the numbers are the server's, not those of robots sharing its cores.
//
// Per robot it records, for every forecast received, its age: now minus the stamp of the observation it
// answers (the robot's clock when Level-1 was taken; same machine, same clock). Observations the server
// superseded (a newer one arrived before the batcher took it) get no forecast; their share is printed.
// Instruction updates are acknowledged, as a real robot does. Prints one row per robot and a fleet row.
#pragma once

#include <string>

namespace pace::load {

struct FleetLoadOptions {
  std::string target;  // HOST:PORT, or several separated by commas (replicas): robot i connects to i mod n
  int robots = 8;
  double rate_hz = 5.0;  // observations per second per robot
  double seconds = 10.0;
  std::string auth_file;  // the server's auth JSON: robot ids and tokens are taken from it (first N by id)
  std::string label;
};

// Returns the process exit code: 0 when every robot got forecasts, 1 when one got none, 2 on bad options.
int RunFleetLoad(const FleetLoadOptions& options);

}  // namespace pace::load
