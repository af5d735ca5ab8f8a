// Wire <-> domain conversions: round trips and the errors untrusted messages must produce.
#include "pace/proto/convert.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>

namespace pace::proto {
namespace {

OccupancyGrid RandomGrid(uint32_t w, uint32_t h, uint32_t seed) {
  OccupancyGrid g = OccupancyGrid::Filled(w, h, 0.1f, kUnknown);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(-1, 1);
  for (auto& c : g.mutable_cells()) c = static_cast<int8_t>(v(rng));
  return g;
}

TEST(GridConvertTest, RoundTripThroughTheWireIsExact) {
  const OccupancyGrid g = RandomGrid(240, 240, 7);
  v1::OccupancyGrid msg;
  GridToProto(g, &msg);
  // -1 travels as the byte 0xFF (int8 two's complement), as common.proto documents.
  ASSERT_EQ(msg.cells().size(), 240u * 240u);
  for (size_t i = 0; i < 64; ++i) {
    EXPECT_EQ(static_cast<int8_t>(msg.cells()[i]), g.cells()[i]);
  }
  // Serialise to bytes and back, as a real call does.
  v1::OccupancyGrid parsed;
  ASSERT_TRUE(parsed.ParseFromString(msg.SerializeAsString()));
  StatusOr<OccupancyGrid> back = GridFromProto(parsed);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(*back, g);
}

TEST(GridConvertTest, UnknownIsTheByteFF) {
  v1::OccupancyGrid msg;
  msg.set_width(2);
  msg.set_height(1);
  msg.set_resolution_m(0.1f);
  msg.set_cells(std::string("\xFF\x01", 2));
  StatusOr<OccupancyGrid> g = GridFromProto(msg);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->At(0, 0), kUnknown);
  EXPECT_EQ(g->At(0, 1), kOccupied);
}

TEST(GridConvertTest, WrongSizesAreClearErrors) {
  v1::OccupancyGrid msg;
  GridToProto(RandomGrid(240, 240, 1), &msg);
  msg.mutable_cells()->pop_back();
  StatusOr<OccupancyGrid> g = GridFromProto(msg);
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(g.status().message(), "grid: 57599 cell bytes, expected 240 x 240 = 57600");

  v1::OccupancyGrid empty;  // width = height = 0: a default message
  EXPECT_EQ(GridFromProto(empty).status().message(), "grid: size 0 x 0 is outside 1..4096 cells per side");

  v1::OccupancyGrid huge;  // must be refused before anything is allocated
  huge.set_width(1u << 31);
  huge.set_height(1u << 31);
  huge.set_resolution_m(0.1f);
  EXPECT_FALSE(GridFromProto(huge).ok());
}

TEST(GridConvertTest, BadCellValuesAndResolutionAreClearErrors) {
  v1::OccupancyGrid msg;
  GridToProto(RandomGrid(4, 4, 3), &msg);
  (*msg.mutable_cells())[5] = 3;  // row 1, col 1
  StatusOr<OccupancyGrid> g = GridFromProto(msg);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("cell 5 (row 1, col 1) has value 3"), std::string::npos);

  GridToProto(RandomGrid(4, 4, 3), &msg);
  msg.set_resolution_m(std::numeric_limits<float>::quiet_NaN());
  EXPECT_FALSE(GridFromProto(msg).ok());
}

v1::Instruction SharpRight() {
  v1::Instruction m;
  m.set_direction(v1::DIRECTION_RIGHT);
  m.set_severity(2);
  m.set_distance(v1::DISTANCE_BIN_SHORT);
  m.set_distance_m(4.0);
  m.set_tightens_to(1);
  m.set_dont_cut(true);
  return m;
}

TEST(InstructionConvertTest, RoundTripKeepsEveryField) {
  StatusOr<Instruction> in = InstructionFromProto(SharpRight());
  ASSERT_TRUE(in.ok()) << in.status().ToString();
  EXPECT_EQ(in->direction, Direction::kRight);
  EXPECT_EQ(in->severity, 2);
  EXPECT_EQ(in->distance, DistanceBin::kShort);
  EXPECT_EQ(in->distance_m, 4.0);
  EXPECT_EQ(in->tightens_to, 1);
  EXPECT_TRUE(in->dont_cut);
  v1::Instruction back;
  InstructionToProto(*in, &back);
  EXPECT_EQ(back.SerializeAsString(), SharpRight().SerializeAsString());
}

TEST(InstructionConvertTest, AbsentDistanceStaysAbsent) {
  v1::Instruction m = SharpRight();
  m.clear_distance_m();
  StatusOr<Instruction> in = InstructionFromProto(m);
  ASSERT_TRUE(in.ok());
  EXPECT_FALSE(in->distance_m.has_value());
}

TEST(InstructionConvertTest, SeverityOutOfRange) {
  v1::Instruction m = SharpRight();
  m.set_severity(4000000000u);  // would be negative if cast to int before checking
  EXPECT_EQ(InstructionFromProto(m).status().message(),
            "instruction: severity 4000000000 is outside 1..6 (0 = not given)");
  m.set_severity(7);
  EXPECT_FALSE(InstructionFromProto(m).ok());
}

TEST(InstructionConvertTest, UnknownAndUnspecifiedEnums) {
  v1::Instruction m = SharpRight();
  m.set_direction(static_cast<v1::Direction>(42));  // open enum: a peer can send this
  EXPECT_EQ(InstructionFromProto(m).status().message(), "instruction: unknown direction value 42");
  m = SharpRight();
  m.set_distance(v1::DISTANCE_BIN_UNSPECIFIED);
  m.clear_distance_m();
  EXPECT_EQ(InstructionFromProto(m).status().message(), "instruction: distance bin is unspecified");
  EXPECT_TRUE(InstructionFromProto(m, /*require_complete=*/false).ok());
}

TEST(InstructionConvertTest, ListNamesTheBadIndexAndEnforcesTheSlotLimit) {
  google::protobuf::RepeatedPtrField<v1::Instruction> list;
  *list.Add() = SharpRight();
  v1::Instruction bad = SharpRight();
  bad.set_direction(v1::DIRECTION_UNSPECIFIED);
  *list.Add() = bad;
  EXPECT_EQ(InstructionsFromProto(list).status().message(),
            "instructions[1]: instruction: direction is unspecified");
  list.Clear();
  for (int i = 0; i < 4; ++i) *list.Add() = SharpRight();
  EXPECT_EQ(InstructionsFromProto(list).status().message(), "instructions: 4 given, at most 3 are accepted");
}

TEST(ForecastConvertTest, RoundTripQuantisesConfidenceToBytes) {
  Forecast f;
  f.level2 = RandomGrid(240, 240, 9);
  f.cell_confidence.assign(240 * 240, 0.5f);
  f.cell_confidence[0] = 1.0f;
  f.subgoal = {3.25, -1.5};
  f.subgoal_confidence = 0.8f;
  f.model_version = "compact/1";
  f.queue_ms = 1.5;
  f.compute_ms = 12.0;
  f.batch_size = 4;
  v1::ForecastResponse msg;
  ForecastToProto(f, /*with_confidence=*/true, &msg);
  StatusOr<Forecast> back = ForecastFromProto(msg);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->level2, f.level2);
  EXPECT_EQ(back->subgoal, f.subgoal);
  EXPECT_EQ(back->model_version, "compact/1");
  EXPECT_EQ(back->batch_size, 4u);
  // 0.5 * 255 = 127.5 rounds to 128; 128 / 255 = 0.50196.
  EXPECT_NEAR(back->cell_confidence[1], 128.0f / 255.0f, 1e-7);
  EXPECT_EQ(back->cell_confidence[0], 1.0f);

  ForecastToProto(f, /*with_confidence=*/false, &msg);
  EXPECT_TRUE(msg.cell_confidence().empty());
}

TEST(PoseConvertTest, NonFiniteRejected) {
  v1::Pose2D p;
  p.set_x(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(PoseFromProto(p).ok());
  v1::Point2D q;
  q.set_y(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(PointFromProto(q).ok());
}

TEST(StatusConvertTest, CodesAndMessagesSurvive) {
  grpc::Status g = ToGrpcStatus(ResourceExhaustedError("server overloaded"));
  EXPECT_EQ(g.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(g.error_message(), "server overloaded");
  EXPECT_EQ(FromGrpcStatus(g), ResourceExhaustedError("server overloaded"));
  EXPECT_TRUE(ToGrpcStatus(Status::Ok()).ok());
}

}  // namespace
}  // namespace pace::proto
