// The Fleet service's auth table (server/src/auth.h) on its own: what a bad auth file is told, and who a
// bearer token makes the caller. No server, no model.
#include "auth.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

namespace pace::server {
namespace {

constexpr const char* kFile = R"({"supervisor_token": "sup", "robots": {"r2": "t2", "r1": "t1"}})";

StatusOr<Caller> Identify(const AuthTable& t, const std::string& authorization) {
  std::multimap<grpc::string_ref, grpc::string_ref> md;
  if (!authorization.empty()) md.emplace("authorization", authorization);
  return t.Identify(md);
}

TEST(AuthTableTest, TokensNameTheRobotOrTheSupervisor) {
  StatusOr<AuthTable> t = AuthTable::FromJson(kFile, "auth.json");
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  EXPECT_TRUE(t->enabled());
  EXPECT_EQ(t->robot_ids(), (std::vector<std::string>{"r1", "r2"}));  // sorted
  StatusOr<Caller> robot = Identify(*t, "Bearer t2");
  ASSERT_TRUE(robot.ok());
  EXPECT_EQ(robot->role, Role::kRobot);
  EXPECT_EQ(robot->robot_id, "r2");
  EXPECT_EQ(RequireSupervisor(*robot).code(), StatusCode::kPermissionDenied);
  StatusOr<Caller> sup = Identify(*t, "Bearer sup");
  ASSERT_TRUE(sup.ok());
  EXPECT_EQ(sup->role, Role::kSupervisor);
  EXPECT_TRUE(RequireSupervisor(*sup).ok());
}

TEST(AuthTableTest, MissingMalformedAndUnknownTokensAreUnauthenticated) {
  StatusOr<AuthTable> t = AuthTable::FromJson(kFile, "auth.json");
  ASSERT_TRUE(t.ok());
  for (const char* bad : {"", "t1", "Basic t1", "Bearer nope", "Bearer "}) {
    StatusOr<Caller> c = Identify(*t, bad);
    ASSERT_FALSE(c.ok()) << bad;
    EXPECT_EQ(c.status().code(), StatusCode::kUnauthenticated) << bad;
  }
  EXPECT_NE(Identify(*t, "").status().message().find("missing"), std::string::npos);
}

TEST(AuthTableTest, WithoutAFileEveryoneIsAcceptedInAnyRole) {
  AuthTable open;
  EXPECT_FALSE(open.enabled());
  StatusOr<Caller> c = Identify(open, "");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->role, Role::kAny);
  EXPECT_TRUE(RequireSupervisor(*c).ok());
  EXPECT_TRUE(open.robot_ids().empty());
}

TEST(AuthTableTest, ABadFileNamesItselfAndTheProblem) {
  const std::map<std::string, std::string> cases = {
      {"[1, 2]", "auth.json: not a JSON object"},
      {R"({"robots": {}})", "auth.json: supervisor_token: missing or empty"},
      {R"({"supervisor_token": "s"})", "auth.json: robots: missing (an object robot id -> token)"},
      {R"({"supervisor_token": "s", "robots": {"": "t"}})", "auth.json: robots: empty robot id"},
      {R"({"supervisor_token": "s", "robots": {"r1": ""}})", "auth.json: robots.r1: token missing or empty"},
      // A shared token would let one robot speak as another, or as the supervisor.
      {R"({"supervisor_token": "s", "robots": {"r1": "s"}})", "auth.json: robots.r1: token is used twice"},
      {R"({"supervisor_token": "s", "robots": {"r1": "t", "r2": "t"}})",
       "auth.json: robots.r2: token is used twice"},
  };
  for (const auto& [json, message] : cases) {
    StatusOr<AuthTable> t = AuthTable::FromJson(json, "auth.json");
    ASSERT_FALSE(t.ok()) << json;
    EXPECT_EQ(t.status().code(), StatusCode::kInvalidArgument) << json;
    EXPECT_EQ(t.status().message(), message) << json;
  }
  StatusOr<AuthTable> missing = AuthTable::Load("/nonexistent/auth.json");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("auth_file"), std::string::npos) << missing.status().message();
}

}  // namespace
}  // namespace pace::server
