#include "pace/client/config.h"

#include <gtest/gtest.h>

namespace pace::client {
namespace {

ClientConfig Valid() {
  ClientConfig c;
  c.robot_id = "rover-1";
  return c;
}

TEST(ClientConfigTest, ValidWithARobotId) { EXPECT_TRUE(Valid().Validate().ok()); }

TEST(ClientConfigTest, ErrorsNameTheSetting) {
  ClientConfig c;
  EXPECT_EQ(c.Validate().message(), "robot_id is empty");
  c = Valid();
  c.observation_rate_hz = 0;
  EXPECT_EQ(c.Validate().message(), "observation_rate_hz = 0 must be in [0.1, 100]");
  c = Valid();
  c.reconnect_max_backoff_s = 0.05;  // below the 0.1 s initial backoff
  EXPECT_EQ(c.Validate().message(), "reconnect_max_backoff_s must be >= reconnect_initial_backoff_s");
}

// Several replicas: entries in order, blanks round the commas trimmed, each entry checked and named by its
// position.
TEST(ClientConfigTest, ServerTakesSeveralReplicasInOrder) {
  ClientConfig c = Valid();
  c.server = "a:1, b:2 ,[::1]:3";
  EXPECT_EQ(c.servers(), (std::vector<std::string>{"a:1", "b:2", "[::1]:3"}));
  EXPECT_TRUE(c.Validate().ok()) << c.Validate().ToString();
  c.server = "a:1,,b:2";
  EXPECT_EQ(c.Validate().message(), "server (entry 2) = \"\" must be HOST:PORT");
  c.server = "a:1,b";
  EXPECT_EQ(c.Validate().message(), "server (entry 2) = \"b\" must be HOST:PORT");
  c.server = "b";
  EXPECT_EQ(c.Validate().message(), "server = \"b\" must be HOST:PORT");
  c = Valid();
  c.welcome_timeout_s = 0;
  EXPECT_EQ(c.Validate().message(), "welcome_timeout_s = 0 must be in [0.1, 3600]");
}

}  // namespace
}  // namespace pace::client
