// pace/planner/cost_terms.h — the Log-MPPI cost as a data contract: one batch, one signature, one term each.
//
// The contract (as Nav2's MPPI critics share their CriticData):
//   Rollouts      the batch every term reads: K rollouts x N steps of controls and states (column t = control
//                 t and the state after it, column-major, see motion_model.h), dt, the model, the command
//                 before column 0, and per rollout arrival[k], first_collision[k], reached[k] and cost[k].
//   CostContext   what the call knows besides the batch: the costmap, the goals, the goal distance
//                 (geodesic GoalField or the Euclidean blend) and the lethal start cell, if any.
//   XTerm::Score(const CostContext& ctx, Rollouts& batch, int k0, int k1)
//                 every term: reads the batch on rows [k0, k1), adds into batch.cost there and writes the
//                 per-rollout results it owns there. Each term holds its own settings (XSettings).
//   CostPipeline  the terms in their order (below); Score() zeroes the rows' costs and runs them all.
// Terms can be tested one by one, and the planner runs disjoint row blocks on different threads.
//
// Order: what each step reads and writes, and its settings (a step reads only what the steps before wrote):
//   1. FindArrival   x, y; writes arrival[k] (not a cost)                         GoalSettings
//   2. ObstacleTerm  x, y, arrival; writes first_collision[k]                     ObstacleSettings
//   3. GoalTerm      x, y, first_collision, arrival; writes reached[k]            GoalSettings
//   4. TerminalTerm  the last x, y, first_collision, reached                      TerminalSettings
//   5. BrakingTerm   x, y, theta, v, yaw_rate(), first_collision, arrival         BrakingSettings
//   6. ControlTerm   v, steer, previous                                           ControlSettings
// Terms 2-6 add into cost[k] in this order, so a rollout's cost is the same float sum whatever the
// threads. Score() does not allocate.
//
// The cost of rollout k, after the authors' polygon-navigation code (planner/README.md, "Method and
// conventions"):
//   obstacle   sum_{t < tc} obstacle_weight * dt * c(p_t)  +  sum_{t >= tc} collision_cost / N
//              c = costmap cost in [0, 1); tc = first step whose cost is lethal (N if none). After a
//              collision the rollout "keeps paying": a collision at step t costs collision_cost (N - t)/N,
//              so an early collision is worse than a late one, and with the default 1e7 even a collision at
//              the last step (1e5) outweighs the largest goal cost a 10 s rollout can run up
//              (200 * 30 m * 10 s = 6e4).
//              With collision_horizon_steps H > 0, a collision at step t < H costs collision_cost (H - t)/H
//              and each step after it at or beyond H costs obstacle_weight * dt. "Lethal" is cost >= 1,
//              with exceptions when the robot already stands on a lethal cell (IsCollision below).
//   goal       sum_t goal_weight * dt * D(p_t), with D frozen at p_tc after a collision (the robot would
//              have stopped at the wall; positions computed through the wall must not earn progress).
//              D is the Euclidean blend below or, with CostContext::field, the geodesic distance of
//              goal_field.h: one term, written once for both (a template on the distance, no virtual call).
//   terminal   terminal_weight * D(p_{N-1}) for rollouts that neither collided nor reached the goal.
//   control    sum_t control_weight_v (v_t - v_{t-1})^2 + control_weight_omega (s_t - s_{t-1})^2,
//              with s the model's second channel (yaw rate or steering angle, motion_model.h) and
//              (v_{-1}, s_{-1}) the robot's current command: penalises jerky sequences.
//   braking    sum_{t < min(tc, H)} braking_weight * dt * v_t^2 over the states that stand on a known cell
//              while their stopping point does not: the point StoppingDistance(v_t) + braking_margin_m
//              ahead, along the heading bent by half the turn the current curvature makes over that
//              distance, is unknown or outside the map. H = braking_horizon_steps. Why: a robot must not
//              drive faster than it can stop within what it knows. Unknown space is not an obstacle (the
//              planner must plan into it), but an occluded corner can hide a wall right behind the
//              visibility boundary; a robot that cannot brake or turn in time (acceleration limits, a car's
//              turning radius) then hits it. A Level-2 forecast turns unknown cells into known ones, which
//              is how it buys speed (planner/README.md, "Safe speed"). Zero for a model with unlimited
//              deceleration (it stops at once).
//
// Goal distance with the Level-1 subgoal G1 and, when present, the Level-2 subgoal G2 (paper section
// "Local Planner and Cost Function Parameters": the distance-to-goal cost incorporates both):
//   D(p) = |p - G1|                                   without G2,
//   D(p) = beta |p - G1| + (1 - beta) |p - G2|         with G2, beta = level1_goal_share in [0, 0.5).
// Why: G2 (beyond the corner, in the forecast) is where the robot must go, G1 (in the observed map) is the
// part of the way it can trust. For beta < 1/2 the blend's unique minimum is G2 (triangle inequality:
// D(p) >= (1 - 2 beta)|p - G2| + beta |G1 - G2| = D(G2) + (1 - 2 beta)|p - G2|), so the robot is always
// drawn to G2, while the beta share bends the approach through G1's observed free space instead of
// straight at a forecast that may be wrong. "Reached" means within goal_tolerance_m of G2 (or G1 alone).
//
// Arrival (Subgoals::final_goal): a robot parks at its mission goal, so a rollout is over at its arrival
// step ta, the first step within goal_tolerance_m of the final goal: the obstacle, goal and braking terms
// charge steps t <= ta only, and a wall beyond the goal is never hit. Without this, every rollout pays the
// goal term for all N steps; a forward-only robot cannot hold still at the goal, so the cheapest rollouts
// circle near it, and in the narrow tip of a room (where the farthest point of a polygon lies) MPPI
// settles on an orbit outside the tolerance instead of driving in.
//
//   pace::planner::CostPipeline pipeline(settings);            // settings: CostSettings
//   (PlannerConfig::cost) pace::planner::Rollouts batch(model, dt, K, N);             // fill v, steer,
//   (omega), x, y, theta pace::planner::CostContext ctx{&costmap, pace::planner::MakeGoalGeometry(subgoals,
//   settings)}; pipeline.Score(ctx, batch, 0, K);                            // batch.cost[k] = S_k
//
// Threading: Score() reads the batch and writes only rows [k0, k1) of its per-rollout arrays.
#pragma once

#include <cmath>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/planner/costmap.h"
#include "pace/planner/motion_model.h"

namespace pace::planner {

class GoalField;  // goal_field.h

// Subgoals in the planner's frame (the grid's robot frame), metres.
struct Subgoals {
  Eigen::Vector2d g1{0.0, 0.0};       // Level-1 subgoal (mission / oracle), always present
  std::optional<Eigen::Vector2d> g2;  // Level-2 subgoal (forecast), when the forecaster gave one
  // The final goal (G2 when given, else G1) is where the mission ends, not a point on the way: a rollout
  // that comes within goal_tolerance_m of it stops there (see "Arrival" above).
  bool final_goal = false;
};

// Per-term settings. Field names carry the term's name, so CostSettings below can hold them all flat
// (PlannerConfig::cost.goal_weight, as before the split) while each term takes only its own struct.
// Validate() names the bad field under `prefix`, e.g. "planner.cost.goal_weight = -1 must be >= 0".

struct ObstacleSettings {
  double obstacle_weight = 50.0;  // per unit of costmap cost per second (paper: 50)
  double collision_cost = 1e7;    // total for a collision at step 0; (N - t)/N of it at step t
  // 0: collisions anywhere in the horizon pay as above. H > 0: a collision at step t < H pays
  // collision_cost (H - t)/H, and every step after a collision at or beyond H pays obstacle_weight * dt
  // (a lethal cell's cost of 1), so a wall met late in the horizon costs what lost progress costs.
  int collision_horizon_steps = 0;
  // 0: off. A > 0: a collision the rollout could still brake out of is not charged as one. Braking along
  // the rollout's own path (a car keeps its curvature at any speed, so the path stays feasible) from the
  // state of step s stops within StoppingDistance(|v_s|) + stop_margin_m; the latest such s that stops
  // short of the lethal step is where the rollout must start braking. When it is at or after step A, the
  // rollout ends there: first_collision = s, its goal distance freezes at p_s (the progress it would lose)
  // and each later step pays obstacle_weight * dt. Collisions the robot is committed to within A steps pay
  // collision_cost as above. Why: over a 10 s horizon a fast rollout meets a wall of a Level-2 map far
  // ahead much more often than a slow one, and charging that wall as a crash makes the update keep the slow
  // rollouts, though the robot will replan long before it gets there.
  int avoidable_after_steps = 0;
  double stop_margin_m = 0.3;  // clearance kept between the braked stop and the collision point
  Status Validate(const std::string& prefix = "cost") const;
};

struct GoalSettings {
  double goal_weight = 200.0;      // per metre of goal distance per second (paper: 200)
  double level1_goal_share = 0.3;  // beta of the G1/G2 blend, in [0, 0.5)
  double goal_tolerance_m = 0.3;   // a rollout within this of the final goal has reached it
  Status Validate(const std::string& prefix = "cost") const;
};

struct TerminalSettings {
  double terminal_weight = 200.0;  // per metre of goal distance at the horizon's end
  Status Validate(const std::string& prefix = "cost") const;
};

struct ControlSettings {
  double control_weight_v = 0.5;      // per (m/s)^2 of speed change between steps
  double control_weight_omega = 0.5;  // per unit^2 of channel-1 change (yaw rate or steering angle)
  Status Validate(const std::string& prefix = "cost") const;
};

// Braking term (see the header comment): weight per (m/s)^2 per second, steps charged, and the clearance
// kept between the stopping point and unknown space (the robot's radius). Weight 0 disables it.
struct BrakingSettings {
  double braking_weight = 1000.0;
  int braking_horizon_steps = 20;  // 2 s at dt 0.1
  double braking_margin_m = 0.3;
  Status Validate(const std::string& prefix = "cost") const;
};

// All terms' settings (PlannerConfig::cost). A term's part converts implicitly (const GoalSettings& g =
// cost) or through the accessors.
struct CostSettings : ObstacleSettings, GoalSettings, TerminalSettings, ControlSettings, BrakingSettings {
  const ObstacleSettings& obstacle() const { return *this; }
  const GoalSettings& goal() const { return *this; }
  const TerminalSettings& terminal() const { return *this; }
  const ControlSettings& control() const { return *this; }
  const BrakingSettings& braking() const { return *this; }
  ObstacleSettings& obstacle() { return *this; }
  GoalSettings& goal() { return *this; }
  TerminalSettings& terminal() { return *this; }
  ControlSettings& control() { return *this; }
  BrakingSettings& braking() { return *this; }

  // Each term's Validate(), in pipeline order.
  Status Validate(const std::string& prefix = "cost") const;
};
// The name before the split into per-term settings.
using CostWeights = CostSettings;

// The goal geometry in float, ready for the batch loops.
struct GoalGeometry {
  float g1x = 0.0f, g1y = 0.0f;
  float g2x = 0.0f, g2y = 0.0f;
  bool has_g2 = false;
  bool final_goal = false;  // Subgoals::final_goal
  float beta = 0.0f;        // share of |p - G1| when has_g2
  float final_x() const { return has_g2 ? g2x : g1x; }
  float final_y() const { return has_g2 ? g2y : g1y; }
};
GoalGeometry MakeGoalGeometry(const Subgoals& goals, const GoalSettings& settings);

// D(p) of the header comment, scalar form (the goal and terminal terms inline the same function).
float GoalDistance(const GoalGeometry& g, float x, float y);

// The robot's own position and cost when it stands on a lethal cell (graded cells, costmap.h).
struct LethalStart {
  float x = 0.0f, y = 0.0f;  // the robot's position, planner frame
  float cost = 0.0f;         // its cell's cost, >= kLethalCost
};

// Whether a state of cost c at (x, y) is a collision: c >= kLethalCost, except, when the robot starts on a
// lethal cell (start != nullptr), at the start position itself (turning in place: a disc cannot hit
// anything) and on cells strictly cheaper than the start's (backing away from the wall).
inline bool IsCollision(float c, float x, float y, const LethalStart* start) {
  if (c < kLethalCost) return false;
  if (start == nullptr) return true;
  constexpr float kSamePlace = 1e-4f;  // m; turning in place keeps x, y bit-identical
  if (std::abs(x - start->x) <= kSamePlace && std::abs(y - start->y) <= kSamePlace) return false;
  return !(c < start->cost - 1e-4f);
}

// The rollout batch: what every term reads and the per-rollout results they write. The 2-D arrays are
// rollouts x steps, column-major (one column = one step of every rollout); column t of the states is the
// state after control t. The planner owns one, sized once (Plan() does not allocate); tests fill small
// ones by hand.
struct Rollouts {
  // Controls in the model's space, clamped: speed v (m/s) and channel 1 `steer` (yaw rate or steering
  // angle, motion_model.h).
  Eigen::ArrayXXf v, steer;
  // The yaw rate of each step (YawRateBatch, or StepAverageBatch with rate limits). Empty when it is `steer`
  // itself (a differential drive without rate limits): read it through yaw_rate().
  Eigen::ArrayXXf omega;
  // The step-average speed the rollout moved with (StepAverageBatch); empty for a model without rate limits.
  Eigen::ArrayXXf v_avg;
  Eigen::ArrayXXf x, y, theta;  // the states, planner frame
  MotionModel model;            // the model the rollouts were made with
  double dt = 0.1;              // step, s
  Control previous;             // the command before column 0 (the robot's current command)
  // Per rollout:
  Eigen::ArrayXi arrival;  // first step within the tolerance of a final goal; N when none (FindArrival)
  // tc: first lethal step, N when none (ObstacleTerm); with avoidable_after_steps, the step where a rollout
  // that can still brake out of its collision must start braking.
  Eigen::ArrayXi first_collision;
  Eigen::ArrayXi reached;  // 1 when a step before tc was within the tolerance of the final goal (GoalTerm)
  Eigen::ArrayXf cost;     // S_k: the terms add into it

  Rollouts() = default;
  // Every array sized for `rollouts` x `steps` (omega and v_avg only where `model` needs them) and zeroed;
  // arrival and first_collision = steps (no arrival, no collision).
  Rollouts(const MotionModel& model, double dt, int rollouts, int steps);

  int rollouts() const { return static_cast<int>(x.rows()); }
  int steps() const { return static_cast<int>(x.cols()); }
  const Eigen::ArrayXXf& yaw_rate() const { return omega.size() != 0 ? omega : steer; }
};

// Everything a term reads besides the batch, fixed for one Plan() call.
struct CostContext {
  const Costmap* map = nullptr;  // obstacle and braking terms
  GoalGeometry goals;            // G1, G2, beta, the final goal (MakeGoalGeometry)
  // The goal distance D(p): the geodesic field computed for `goals` (goal_field.h), or, when nullptr, the
  // Euclidean blend GoalDistance(). "Reached" and arrival are Euclidean either way.
  const GoalField* field = nullptr;
  // Set when the robot stands on a lethal cell: then turning in place and backing away are no collisions
  // (IsCollision).
  const LethalStart* lethal_start = nullptr;
};

// Step 1 (not a cost): arrival[k] on rows [k0, k1), the first step within goal_tolerance_m of the final goal;
// N for every row when ctx.goals.final_goal is off.
void FindArrival(const GoalSettings& settings, const CostContext& ctx, Rollouts& batch, int k0, int k1);

// The obstacle / collision term. Writes first_collision[k] (tc, N when collision-free). Steps after
// arrival[k] cost nothing and cannot collide. A step collides by IsCollision() with ctx.lethal_start, so
// on a lethal cell a rollout that turns in place or moves away from the wall is no collision, one that
// stays in the disc without backing away is. A step's midpoint with the one before is checked too (not
// charged). Steps that do not collide are charged obstacle_weight * dt * c, c itself above 1 inside the disc.
struct ObstacleTerm {
  ObstacleSettings settings;
  void Score(const CostContext& ctx, Rollouts& batch, int k0, int k1) const;
};

// The goal term with D of ctx. Reads first_collision and arrival (steps after arrival[k] add nothing);
// writes reached[k] (1 when some step before tc was within the tolerance of the final goal, else 0).
struct GoalTerm {
  GoalSettings settings;
  void Score(const CostContext& ctx, Rollouts& batch, int k0, int k1) const;
};

// The terminal term with D of ctx, for rows with first_collision == N and reached == 0.
struct TerminalTerm {
  TerminalSettings settings;
  void Score(const CostContext& ctx, Rollouts& batch, int k0, int k1) const;
};

// The braking term (header comment) on v, yaw_rate(), theta and the model's deceleration; reads
// first_collision and arrival (steps after either are not charged).
struct BrakingTerm {
  BrakingSettings settings;
  void Score(const CostContext& ctx, Rollouts& batch, int k0, int k1) const;
};

// The control-smoothness term on the model's two channels (v, steer), from `previous` on.
struct ControlTerm {
  ControlSettings settings;
  void Score(const CostContext& ctx, Rollouts& batch, int k0, int k1) const;
};

// The whole cost: zeroes cost on rows [k0, k1), then runs FindArrival (with goal.settings) and the terms in
// the header's order.
struct CostPipeline {
  ObstacleTerm obstacle;
  GoalTerm goal;
  TerminalTerm terminal;
  BrakingTerm braking;
  ControlTerm control;

  CostPipeline() : CostPipeline(CostSettings{}) {}
  explicit CostPipeline(const CostSettings& s) : obstacle{s}, goal{s}, terminal{s}, braking{s}, control{s} {}
  void Score(const CostContext& ctx, Rollouts& batch, int k0, int k1) const;
};

}  // namespace pace::planner
