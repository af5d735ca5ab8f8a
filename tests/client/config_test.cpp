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

}  // namespace
}  // namespace pace::client
