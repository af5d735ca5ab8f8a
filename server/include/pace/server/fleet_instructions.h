// pace/server/fleet_instructions.h — the life cycle of a supervisor note for one robot (server/README.md,
// "Fleet", "Life cycle").
//
// A note is what one SendInstruction carries for one robot: 1..3 instructions, an id, a time-to-live.
// Distances in it refer to where the robot was when the note was issued. The server tracks, per note, the
// distance the robot has driven since (`travelled_m`, summed from positive increments of the robot's
// reported odometry_m, so a robot whose odometry restarts at 0 is not credited with negative travel), and
// from it each instruction's remaining distance `distance_at_issue - travelled_m` and its bin. This happens
// in the fleet core on every accepted observation (pace/server/fleet_core.h, FleetCore::Observe).
//
// An instruction is passed once its remaining distance is below -kPassedMarginM (the robot is past the start
// of the turn by a margin: a turn is taken while remaining is around 0). A note is RETIRED when all its
// instructions are passed and EXPIRED when its time-to-live runs out first. An instruction given only as a
// bin has no metres: it is tracked from the bin's representative distance (short 2.5 m, medium 7.5 m,
// long 15 m).
//
//   TrackedNote note = MakeNote("n-1", "rover-1", instructions, now_ns, ttl_ns);
//   AdvanceNote(&note, /*delta_odometry_m=*/0.4);
//   std::vector<Instruction> now = CurrentInstructions(note);   // distances and bins as they stand
//
// Threading: value types and pure functions.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pace/core/instruction.h"

namespace pace::server {

inline constexpr double kPassedMarginM = 1.0;  // past the turn's start by this much = passed

// Same values as pace.v1.DeliveryState.
enum class NoteState : int {
  kAccepted = 1,
  kDelivered = 2,
  kAcknowledged = 3,
  kRejected = 4,
  kExpired = 5,
  kRetired = 6,
  kUnknownRobot = 7,  // a SendInstruction result only: no such robot; never a stored note's state
};
bool IsActive(NoteState s);  // accepted, delivered or acknowledged

struct TrackedNote {
  std::string instruction_id;
  std::string robot_id;
  std::string issued_by;                  // "supervisor", for the audit log
  std::vector<Instruction> instructions;  // as issued (distance_m / bin at issue)
  int64_t issued_unix_ns = 0;
  int64_t expires_unix_ns = 0;
  double travelled_m = 0.0;  // driven since issue
  // The robot's reported odometry_m when travelled_m was last brought up to date; none until the core has
  // seen the robot's odometry with the note accepted. Stored with travelled_m, so that a replica (or a
  // restarted server) taking the note over adds the robot's travel since, however far it drove meanwhile
  // (server/README.md, "Several replicas").
  std::optional<double> odometry_mark_m;
  NoteState state = NoteState::kAccepted;
  // Bumped on every change the fleet core makes; a store keeps the highest revision it was given, so writes
  // made outside the registry lock may arrive in any order (pace/server/fleet_store.h).
  uint64_t revision = 0;
};

// Distance an instruction refers to at issue: distance_m, else the bin's representative distance.
double IssuedDistanceM(const Instruction& instruction);
// Remaining distance of instruction i of `note` (negative once past).
double RemainingM(const TrackedNote& note, size_t i);
// The instructions not yet passed, with distance_m and the bin recomputed from the remaining distance.
std::vector<Instruction> CurrentInstructions(const TrackedNote& note);
// Adds travel (negative deltas count as 0). Returns true when the set of passed instructions or any bin
// changed (the robot needs a new InstructionUpdate). Retires the note when all are passed.
bool AdvanceNote(TrackedNote* note, double delta_odometry_m);
// Expires an active note whose ttl ran out; returns true when it changed.
bool ExpireNote(TrackedNote* note, int64_t now_unix_ns);

// The forecaster's input for a robot: the supervisor's current instructions first (in the order given),
// then the on-board co-pilot's, at most kMaxInstructionSlots; each completed for the model (a missing
// severity becomes 6 for straight and 3 for a turn, as the parser's default for an unstated turn; a missing
// bin comes from distance_m, else medium).
std::vector<Instruction> MergeInstructions(const std::vector<Instruction>& supervisor,
                                           const std::vector<Instruction>& onboard);

}  // namespace pace::server
