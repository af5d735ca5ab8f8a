// libFuzzer target: arbitrary bytes as a pace.v1.ForecastRequest, through the conversions and checks that
// Forecaster.Forecast applies before a request reaches the batcher (server/src/server.cpp, in its order:
// GridFromProto, InstructionsFromProto, models::ValidateForecastInput); and the same bytes as the
// ForecastResponse a robot decodes (ForecastFromProto). Every rejection must be INVALID_ARGUMENT with a
// message; whatever is accepted must convert back to the same wire values. Built and run by
// tests/fuzz/run_fuzz.sh forecast_request.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_proto_support.h"
#include "pace/models/input.h"
#include "pace/proto/convert.h"
#include "pace/v1/forecaster.pb.h"

namespace {

using pace::fuzz::ExpectRejected;
using pace::fuzz::Fail;

// The shapes of tests/proto/convert_test.cpp: a standard grid of every cell value, a small one.
pace::OccupancyGrid PatternGrid(uint32_t width, uint32_t height, float resolution_m) {
  pace::OccupancyGrid g = pace::OccupancyGrid::Filled(width, height, resolution_m, -1);
  for (uint32_t r = 0; r < height; ++r) {
    for (uint32_t c = 0; c < width; ++c) {
      g.Set(static_cast<int>(r), static_cast<int>(c), static_cast<int8_t>((r * 7 + c * 3) % 3 - 1));
    }
  }
  return g;
}

void WriteSeeds() {
  using namespace pace;
  Instruction sharp_right{Direction::kRight, 2, DistanceBin::kShort, 5.0};
  Instruction four_left{Direction::kLeft, 4, DistanceBin::kMedium, std::nullopt};
  four_left.tightens_to = 3;
  four_left.caution = true;
  v1::ForecastRequest req;
  proto::GridToProto(PatternGrid(kStandardGridSize, kStandardGridSize, kStandardResolutionM),
                     req.mutable_level1());
  req.mutable_level1_subgoal()->set_x(3.0);
  req.set_request_id("seed-1");
  fuzz::WriteSeed("standard-unconditioned", req.SerializeAsString());
  proto::InstructionToProto(sharp_right, req.add_instructions());
  proto::InstructionToProto(four_left, req.add_instructions());
  fuzz::WriteSeed("standard-two-instructions", req.SerializeAsString());
  v1::ForecastRequest small;
  proto::GridToProto(PatternGrid(4, 4, 0.5f), small.mutable_level1());
  proto::InstructionToProto(sharp_right, small.add_instructions());
  fuzz::WriteSeed("small-grid", small.SerializeAsString());
  Forecast f;
  f.level2 = PatternGrid(8, 6, 0.1f);
  f.subgoal = Eigen::Vector2d(1.5, -0.5);
  f.cell_confidence.assign(48, 0.75f);
  f.model_version = "compact/1";
  v1::ForecastResponse resp;
  proto::ForecastToProto(f, /*with_confidence=*/true, &resp);
  fuzz::WriteSeed("response-with-confidence", resp.SerializeAsString());
}

void CheckGridRoundTrip(const pace::v1::OccupancyGrid& wire, const pace::OccupancyGrid& grid) {
  pace::v1::OccupancyGrid back;
  pace::proto::GridToProto(grid, &back);
  if (back.width() != wire.width() || back.height() != wire.height() || back.cells() != wire.cells() ||
      back.resolution_m() != wire.resolution_m()) {
    Fail("grid: accepted, but does not convert back to the same wire values");
  }
}

void CheckInstructionsRoundTrip(const google::protobuf::RepeatedPtrField<pace::v1::Instruction>& wire,
                                const std::vector<pace::Instruction>& domain, bool require_complete) {
  google::protobuf::RepeatedPtrField<pace::v1::Instruction> back;
  for (const pace::Instruction& in : domain) pace::proto::InstructionToProto(in, back.Add());
  pace::StatusOr<std::vector<pace::Instruction>> again =
      pace::proto::InstructionsFromProto(back, require_complete);
  if (!again.ok() || *again != domain) Fail("instructions: accepted, but the round trip changes them");
  if (static_cast<size_t>(wire.size()) != domain.size()) Fail("instructions: count changed");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) { return pace::fuzz::InitializeMessageTarget(WriteSeeds); }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace pace;
  const int n = static_cast<int>(size);
  v1::ForecastRequest request;
  if (request.ParseFromArray(data, n)) {  // gRPC refuses what does not parse before the handler runs
    models::ForecastInput input;
    StatusOr<OccupancyGrid> grid = proto::GridFromProto(request.level1());
    if (!grid.ok()) {
      ExpectRejected(grid.status().WithPrefix("level1"), "level1");
    } else {
      CheckGridRoundTrip(request.level1(), *grid);
      input.level1 = *std::move(grid);
      StatusOr<std::vector<Instruction>> instructions = proto::InstructionsFromProto(request.instructions());
      if (!instructions.ok()) {
        ExpectRejected(instructions.status(), "instructions");
      } else {
        CheckInstructionsRoundTrip(request.instructions(), *instructions, /*require_complete=*/true);
        input.instructions = *std::move(instructions);
        const Status valid = models::ValidateForecastInput(input);
        if (!valid.ok()) ExpectRejected(valid, "ValidateForecastInput");
        if (!valid.ok() && input.level1.width() == kStandardGridSize &&
            input.level1.height() == kStandardGridSize &&
            input.level1.resolution_m() == kStandardResolutionM) {
          Fail(
              "ValidateForecastInput rejects a standard grid with instructions InstructionsFromProto "
              "accepted: " +
              valid.ToString());
        }
      }
    }
    const grpc::Status wire = proto::ToGrpcStatus(InvalidArgumentError("x"));
    if (wire.error_code() != grpc::StatusCode::INVALID_ARGUMENT) Fail("ToGrpcStatus changes the code");
  }
  v1::ForecastResponse response;
  if (response.ParseFromArray(data, n)) {
    StatusOr<Forecast> f = proto::ForecastFromProto(response);
    if (!f.ok()) {
      ExpectRejected(f.status(), "ForecastFromProto");
    } else {
      CheckGridRoundTrip(response.level2(), f->level2);
      for (float c : f->cell_confidence) {
        if (!(c >= 0.0f && c <= 1.0f)) Fail("cell_confidence outside 0..1");
      }
    }
  }
  return 0;
}
