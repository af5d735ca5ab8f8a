// pace/proto/convert.h — the edge between the wire (pace.v1 messages) and the domain types of pace/core.
//
// server/ and client/ call these as soon as a message arrives and just before one leaves; nothing past
// them sees a protobuf type. Every *FromProto validates: wire data is untrusted, and a bad value becomes an
// INVALID_ARGUMENT naming the field, never a crash or a silently clamped value.
//
//   pace::StatusOr<pace::OccupancyGrid> grid = pace::proto::GridFromProto(request.level1());
//   if (!grid.ok()) return pace::proto::ToGrpcStatus(grid.status().WithPrefix("level1"));
//
// Threading: free functions without shared state.
#pragma once

#include <vector>

#include <grpcpp/support/status.h>

#include "pace/core/forecast.h"
#include "pace/core/grid.h"
#include "pace/core/instruction.h"
#include "pace/core/pose.h"
#include "pace/core/status.h"
#include "pace/v1/common.pb.h"
#include "pace/v1/forecaster.pb.h"

namespace pace::proto {

// Grid: validates sizes, resolution, cells length and every cell value.
StatusOr<OccupancyGrid> GridFromProto(const v1::OccupancyGrid& msg);
void GridToProto(const OccupancyGrid& grid, v1::OccupancyGrid* msg);

// Instruction: rejects enum values outside the declared ones and severities above 6. With
// `require_complete`, direction, severity and distance bin must be specified.
StatusOr<Instruction> InstructionFromProto(const v1::Instruction& msg, bool require_complete = true);
void InstructionToProto(const Instruction& instruction, v1::Instruction* msg);
// A list: each element as above (message names the index), at most `max_count`.
StatusOr<std::vector<Instruction>> InstructionsFromProto(
    const google::protobuf::RepeatedPtrField<v1::Instruction>& msgs, bool require_complete = true,
    size_t max_count = kMaxInstructionSlots);

// Points and poses: reject NaN and infinity.
StatusOr<Eigen::Vector2d> PointFromProto(const v1::Point2D& msg);
void PointToProto(const Eigen::Vector2d& p, v1::Point2D* msg);
StatusOr<Pose2D> PoseFromProto(const v1::Pose2D& msg);
void PoseToProto(const Pose2D& pose, v1::Pose2D* msg);

// Forecast -> ForecastResponse (cell confidences quantised to bytes when present and `with_confidence`).
void ForecastToProto(const Forecast& forecast, bool with_confidence, v1::ForecastResponse* msg);
// ForecastResponse -> Forecast, validated (used by clients).
StatusOr<Forecast> ForecastFromProto(const v1::ForecastResponse& msg);

// Status <-> grpc::Status: the codes share numeric values.
grpc::Status ToGrpcStatus(const Status& status);
Status FromGrpcStatus(const grpc::Status& status);

}  // namespace pace::proto
