#include "pace/core/instruction.h"

#include <gtest/gtest.h>

#include <limits>

namespace pace {
namespace {

TEST(InstructionTest, SeverityBinsFollowThePaper) {
  // The paper's bins: 6: < 30, 5: < 60, 4: < 90, 3: < 120, 2: < 150, 1: >= 150. Bin edges belong to the
  // tighter bin: 90 degrees (a square corner) is severity 3.
  EXPECT_EQ(SeverityFromTurnDegrees(0.0), 6);
  EXPECT_EQ(SeverityFromTurnDegrees(29.9), 6);
  EXPECT_EQ(SeverityFromTurnDegrees(30.0), 5);
  EXPECT_EQ(SeverityFromTurnDegrees(45.0), 5);
  EXPECT_EQ(SeverityFromTurnDegrees(89.99), 4);
  EXPECT_EQ(SeverityFromTurnDegrees(90.0), 3);
  EXPECT_EQ(SeverityFromTurnDegrees(-90.0), 3);  // sign is the direction's business
  EXPECT_EQ(SeverityFromTurnDegrees(120.0), 2);
  EXPECT_EQ(SeverityFromTurnDegrees(150.0), 1);
  EXPECT_EQ(SeverityFromTurnDegrees(180.0), 1);
  EXPECT_EQ(SeverityFromTurnDegrees(std::numeric_limits<double>::quiet_NaN()), 0);
}

TEST(InstructionTest, DistanceBins) {
  // short < 5 m, medium < 10 m, long >= 10 m: exactly 10 m is long, exactly 5 m is medium.
  EXPECT_EQ(DistanceBinFromMeters(0.0), DistanceBin::kShort);
  EXPECT_EQ(DistanceBinFromMeters(4.99), DistanceBin::kShort);
  EXPECT_EQ(DistanceBinFromMeters(5.0), DistanceBin::kMedium);
  EXPECT_EQ(DistanceBinFromMeters(9.99), DistanceBin::kMedium);
  EXPECT_EQ(DistanceBinFromMeters(10.0), DistanceBin::kLong);
  EXPECT_EQ(DistanceBinFromMeters(-1.0), DistanceBin::kUnspecified);
}

Instruction SharpRightIn5() {
  Instruction in;
  in.direction = Direction::kRight;
  in.severity = 2;
  in.distance = DistanceBin::kMedium;
  in.distance_m = 5.0;
  return in;
}

TEST(InstructionTest, ValidCompleteInstructionPasses) {
  EXPECT_TRUE(ValidateInstruction(SharpRightIn5()).ok());
}

TEST(InstructionTest, SeverityOutOfRange) {
  Instruction in = SharpRightIn5();
  in.severity = 7;
  EXPECT_EQ(ValidateInstruction(in).message(), "instruction: severity 7 is outside 1..6 (0 = not given)");
  in.severity = -1;
  EXPECT_FALSE(ValidateInstruction(in).ok());
  in = SharpRightIn5();
  in.tightens_to = 9;
  EXPECT_EQ(ValidateInstruction(in).message(), "instruction: tightens_to 9 is outside 1..6 (0 = not given)");
}

TEST(InstructionTest, UnspecifiedFieldsRejectedOnlyWhenCompleteIsRequired) {
  Instruction in = SharpRightIn5();
  in.direction = Direction::kUnspecified;
  EXPECT_EQ(ValidateInstruction(in).message(), "instruction: direction is unspecified");
  EXPECT_TRUE(ValidateInstruction(in, /*require_complete=*/false).ok());
  in = SharpRightIn5();
  in.severity = 0;
  EXPECT_EQ(ValidateInstruction(in).message(), "instruction: severity is unspecified (expected 1..6)");
  in = SharpRightIn5();
  in.distance = DistanceBin::kUnspecified;
  EXPECT_EQ(ValidateInstruction(in).message(), "instruction: distance bin is unspecified");
}

TEST(InstructionTest, UnknownEnumValuesRejected) {
  Instruction in = SharpRightIn5();
  in.direction = static_cast<Direction>(9);
  EXPECT_EQ(ValidateInstruction(in, false).message(), "instruction: unknown direction value 9");
  in = SharpRightIn5();
  in.distance = static_cast<DistanceBin>(-2);
  EXPECT_EQ(ValidateInstruction(in, false).message(), "instruction: unknown distance bin value -2");
}

TEST(InstructionTest, DistanceMustAgreeWithBinAndBeFinite) {
  Instruction in = SharpRightIn5();
  in.distance = DistanceBin::kShort;  // 5 m is medium
  EXPECT_EQ(ValidateInstruction(in).message(),
            "instruction: distance_m 5 m lies in bin medium but the distance bin says short");
  in = SharpRightIn5();
  in.distance_m = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(ValidateInstruction(in).ok());
  in.distance_m = -3.0;
  EXPECT_FALSE(ValidateInstruction(in).ok());
}

TEST(InstructionTest, ListValidationNamesTheIndexAndTheLimit) {
  Instruction bad = SharpRightIn5();
  bad.severity = 8;
  Status s = ValidateInstructions({SharpRightIn5(), bad});
  EXPECT_EQ(s.message(), "instructions[1]: instruction: severity 8 is outside 1..6 (0 = not given)");
  std::vector<Instruction> four(4, SharpRightIn5());
  EXPECT_EQ(ValidateInstructions(four).message(), "instructions: 4 given, at most 3 are accepted");
  EXPECT_TRUE(ValidateInstructions({}).ok());
}

TEST(InstructionTest, ToStringIsReadable) { EXPECT_EQ(ToString(SharpRightIn5()), "right 2 medium (5 m)"); }

TEST(InstructionTest, NamesReadBackToTheirValues) {
  for (const Direction d :
       {Direction::kStraight, Direction::kLeft, Direction::kRight, Direction::kUnspecified}) {
    EXPECT_EQ(DirectionFromName(DirectionName(d)), d) << DirectionName(d);
  }
  for (const DistanceBin b :
       {DistanceBin::kShort, DistanceBin::kMedium, DistanceBin::kLong, DistanceBin::kUnspecified}) {
    EXPECT_EQ(DistanceBinFromName(DistanceBinName(b)), b) << DistanceBinName(b);
  }
  EXPECT_FALSE(DirectionFromName("Left")) << "case-sensitive";
  EXPECT_FALSE(DirectionFromName("invalid"));
  EXPECT_FALSE(DistanceBinFromName(""));
  EXPECT_FALSE(DistanceBinFromName("near"));
}

}  // namespace
}  // namespace pace
