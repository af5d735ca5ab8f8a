// The instruction life cycle (pace/server/fleet_instructions.h): remaining distance, bins, retirement,
// expiry, and the supervisor / on-board merge rule. Expected values are hand-derived in each test.
#include "pace/server/fleet_instructions.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/instructions.h"

namespace pace::server {
namespace {

using pace::testing::Turn;

TrackedNote Note(std::vector<Instruction> ins) {
  TrackedNote n;
  n.instruction_id = "n";
  n.robot_id = "r";
  n.instructions = std::move(ins);
  n.issued_unix_ns = 0;
  n.expires_unix_ns = 1000;
  return n;
}

TEST(FleetInstructionsTest, RemainingDistanceAndBinFollowOdometry) {
  // "sharp right in 12 m": long (>= 10 m). After 3 m: 9 m left, medium (< 10). After 5 m more: 4 m, short.
  TrackedNote n = Note({Turn(Direction::kRight, 2, 12.0)});
  EXPECT_EQ(CurrentInstructions(n)[0].distance, DistanceBin::kLong);
  EXPECT_TRUE(AdvanceNote(&n, 3.0));  // long -> medium: the robot needs an update
  EXPECT_DOUBLE_EQ(RemainingM(n, 0), 9.0);
  EXPECT_EQ(CurrentInstructions(n)[0].distance, DistanceBin::kMedium);
  EXPECT_FALSE(AdvanceNote(&n, 0.5));  // 8.5 m: still medium, nothing to push
  EXPECT_TRUE(AdvanceNote(&n, 4.5));   // 4 m: short
  EXPECT_DOUBLE_EQ(*CurrentInstructions(n)[0].distance_m, 4.0);
  EXPECT_EQ(CurrentInstructions(n)[0].distance, DistanceBin::kShort);
  EXPECT_EQ(n.state, NoteState::kAccepted);
}

TEST(FleetInstructionsTest, PassedInstructionsDropAndTheNoteRetires) {
  // Two turns at 2 m and 6 m. After 3.5 m the first is 1.5 m behind (past the 1 m margin): one left, at
  // 6 - 3.5 = 2.5 m. After 4 m more the second is 1.5 m behind: the note retires.
  TrackedNote n = Note({Turn(Direction::kLeft, 3, 2.0), Turn(Direction::kRight, 4, 6.0)});
  EXPECT_TRUE(AdvanceNote(&n, 3.5));
  ASSERT_EQ(CurrentInstructions(n).size(), 1u);
  EXPECT_EQ(CurrentInstructions(n)[0].direction, Direction::kRight);
  EXPECT_DOUBLE_EQ(*CurrentInstructions(n)[0].distance_m, 2.5);
  EXPECT_TRUE(AdvanceNote(&n, 4.0));
  EXPECT_TRUE(CurrentInstructions(n).empty());
  EXPECT_EQ(n.state, NoteState::kRetired);
  EXPECT_FALSE(AdvanceNote(&n, 1.0));  // a retired note no longer changes
}

TEST(FleetInstructionsTest, InsideTheTurnTheDistanceIsZeroNotNegative) {
  // 0.5 m past the start of a turn at 1 m: remaining -0.5 (within the 1 m margin) is reported as 0, short.
  TrackedNote n = Note({Turn(Direction::kLeft, 1, 1.0)});
  AdvanceNote(&n, 1.5);
  EXPECT_DOUBLE_EQ(RemainingM(n, 0), -0.5);
  ASSERT_EQ(CurrentInstructions(n).size(), 1u);
  EXPECT_DOUBLE_EQ(*CurrentInstructions(n)[0].distance_m, 0.0);
}

TEST(FleetInstructionsTest, NegativeOrNanOdometryDeltasAreIgnored) {
  TrackedNote n = Note({Turn(Direction::kLeft, 3, 5.0)});
  EXPECT_FALSE(AdvanceNote(&n, -2.0));
  EXPECT_FALSE(AdvanceNote(&n, std::nan("")));
  EXPECT_DOUBLE_EQ(n.travelled_m, 0.0);
}

TEST(FleetInstructionsTest, BinOnlyInstructionsUseTheBinMidpoint) {
  // "left, medium distance" without metres: tracked from 7.5 m.
  Instruction in;
  in.direction = Direction::kLeft;
  in.severity = 3;
  in.distance = DistanceBin::kMedium;
  EXPECT_DOUBLE_EQ(IssuedDistanceM(in), 7.5);
  TrackedNote n = Note({in});
  AdvanceNote(&n, 3.0);
  EXPECT_DOUBLE_EQ(*CurrentInstructions(n)[0].distance_m, 4.5);
}

TEST(FleetInstructionsTest, ExpiryAtTheTtl) {
  TrackedNote n = Note({Turn(Direction::kLeft, 3, 5.0)});
  EXPECT_FALSE(ExpireNote(&n, 999));  // expires_unix_ns = 1000
  EXPECT_TRUE(ExpireNote(&n, 1000));
  EXPECT_EQ(n.state, NoteState::kExpired);
  EXPECT_FALSE(ExpireNote(&n, 2000));
  EXPECT_FALSE(AdvanceNote(&n, 10.0));
}

TEST(FleetInstructionsTest, MergeSupervisorFirstThenOnboardUpToThreeAndCompleted) {
  // Supervisor: right 2 at 4 m, and "go straight" with no severity and no bin but 12 m -> severity 6, long.
  // On-board: left 3 at 3 m, left 5 at 8 m: only the first fits in the 3 slots.
  Instruction straight;
  straight.direction = Direction::kStraight;
  straight.distance_m = 12.0;
  const std::vector<Instruction> merged =
      MergeInstructions({Turn(Direction::kRight, 2, 4.0), straight},
                        {Turn(Direction::kLeft, 3, 3.0), Turn(Direction::kLeft, 5, 8.0)});
  ASSERT_EQ(merged.size(), 3u);
  EXPECT_EQ(merged[0].direction, Direction::kRight);
  EXPECT_EQ(merged[1].direction, Direction::kStraight);
  EXPECT_EQ(merged[1].severity, 6);
  EXPECT_EQ(merged[1].distance, DistanceBin::kLong);
  EXPECT_EQ(merged[2].direction, Direction::kLeft);
  EXPECT_EQ(merged[2].severity, 3);
  for (const Instruction& in : merged) EXPECT_TRUE(ValidateInstruction(in, true).ok()) << ToString(in);
}

}  // namespace
}  // namespace pace::server
