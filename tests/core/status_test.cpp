#include "pace/core/status.h"

#include <gtest/gtest.h>

namespace pace {
namespace {

TEST(StatusTest, DefaultIsOkAndPrintsOk) {
  Status s;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.ToString(), "OK");
}

TEST(StatusTest, CodesMatchGrpcNumbering) {
  // gRPC's canonical codes (grpc/impl/codegen/status.h): INVALID_ARGUMENT = 3, RESOURCE_EXHAUSTED = 8,
  // UNAUTHENTICATED = 16. The server converts by cast, so the numbers must be these.
  EXPECT_EQ(static_cast<int>(StatusCode::kInvalidArgument), 3);
  EXPECT_EQ(static_cast<int>(StatusCode::kResourceExhausted), 8);
  EXPECT_EQ(static_cast<int>(StatusCode::kUnauthenticated), 16);
  EXPECT_STREQ(StatusCodeName(StatusCode::kDeadlineExceeded), "DEADLINE_EXCEEDED");
}

TEST(StatusTest, PrefixAddsContextAndKeepsCode) {
  Status s = InvalidArgumentError("cell 3 has value 7").WithPrefix("level1");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "level1: cell 3 has value 7");
  EXPECT_EQ(s.ToString(), "INVALID_ARGUMENT: level1: cell 3 has value 7");
  EXPECT_TRUE(Status::Ok().WithPrefix("x").ok());
}

Status FailsWhenNegative(int v) {
  if (v < 0) return OutOfRangeError("negative");
  return Status::Ok();
}
Status Chain(int v) {
  PACE_RETURN_IF_ERROR(FailsWhenNegative(v));
  return NotFoundError("reached the end");
}

TEST(StatusTest, ReturnIfErrorPropagatesFirstFailure) {
  EXPECT_EQ(Chain(-1).code(), StatusCode::kOutOfRange);
  EXPECT_EQ(Chain(1).code(), StatusCode::kNotFound);
}

TEST(StatusOrTest, HoldsValueOrStatus) {
  StatusOr<int> good = 42;
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 42);
  StatusOr<int> bad = InvalidArgumentError("no");
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().message(), "no");
}

}  // namespace
}  // namespace pace
