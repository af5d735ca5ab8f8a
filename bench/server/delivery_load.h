// pace-load --robots N --send-through HOST:PORT: how fast notes and emergency stops reach robots. N robots
// hold Fleet.Connect streams to --target (hello only, no observations; instruction lists are
// acknowledged, as a real robot does). A supervisor sends --notes notes one at a time, each to one robot in
// turn, then --stops emergency stops of all N robots (each released again before the next), through
// --send-through: another replica of the same fleet (server/README.md, "Several replicas"), or --target
// itself for the one-replica baseline.
//
// Delivery latency of a note: from just before the supervisor's SendInstruction call to the first
// instruction list on the robot's stream that holds its id. Of a stop, per robot: from just before the
// EmergencyStop call to the robot's engaged stop. Same machine, same steady clock.
#pragma once

#include <string>

namespace pace::load {

struct DeliveryLoadOptions {
  std::string target;        // HOST:PORT the robots connect to; a comma list spreads them, robot i on i mod n
  std::string send_through;  // HOST:PORT the supervisor calls
  int robots = 8;
  int notes = 200;
  int stops = 20;
  std::string label;
};

// Returns the process exit code: 0 when every note and stop arrived, 1 otherwise, 2 on setup failures.
int RunDeliveryLoad(const DeliveryLoadOptions& options);

}  // namespace pace::load
