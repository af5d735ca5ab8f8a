#include "pace/server/config.h"

#include <gtest/gtest.h>

namespace pace::server {
namespace {

TEST(ServerConfigTest, DefaultsAreValidAndLoopback) {
  ServerConfig c;
  EXPECT_TRUE(c.Validate().ok()) << c.Validate().ToString();
  EXPECT_EQ(c.listen, "127.0.0.1:50051");  // never exposed beyond the machine unless asked
}

TEST(ServerConfigTest, ErrorsNameTheSetting) {
  ServerConfig c;
  c.listen = "nowhere";
  EXPECT_EQ(c.Validate().message(), "listen = \"nowhere\" must be HOST:PORT");
  c = ServerConfig();
  c.max_batch_size = 0;
  EXPECT_EQ(c.Validate().message(), "max_batch_size = 0 must be in 1..256");
  c = ServerConfig();
  c.max_queue_delay_ms = -1;
  EXPECT_EQ(c.Validate().message(), "max_queue_delay_ms = -1 must be in [0, 1000]");
  c = ServerConfig();
  c.max_message_bytes = 1000;  // a 240 x 240 grid alone is 57 600 bytes
  EXPECT_EQ(c.Validate().message(), "max_message_bytes = 1000 must be in 65536..1073741824");
  c = ServerConfig();
  c.metrics_listen = "";  // empty disables metrics
  EXPECT_TRUE(c.Validate().ok());
}

}  // namespace
}  // namespace pace::server
