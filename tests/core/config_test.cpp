#include "pace/core/config.h"
#include "pace/core/text.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>

namespace pace {
namespace {

TEST(ConfigTest, MessagesNameFieldValueAndRule) {
  EXPECT_EQ(CheckPositive("planner.dt_s", -0.1).message(), "planner.dt_s = -0.1 must be > 0");
  EXPECT_EQ(CheckCount("planner.rollouts", 0, 1, 100000).message(),
            "planner.rollouts = 0 must be in 1..100000");
  EXPECT_EQ(CheckInRange("lambda", 2.0, 0.0, 1.0).message(), "lambda = 2 must be in [0, 1]");
}

TEST(ConfigTest, NanNeverPasses) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(CheckFinite("x", nan).ok());
  EXPECT_FALSE(CheckPositive("x", nan).ok());
  EXPECT_FALSE(CheckNonNegative("x", nan).ok());
  EXPECT_FALSE(CheckInRange("x", nan, -1.0, 1.0).ok());
  EXPECT_FALSE(CheckPositive("x", std::numeric_limits<double>::infinity()).ok());
}

TEST(ConfigTest, BoundsAreInclusive) {
  EXPECT_TRUE(CheckInRange("x", 1.0, 0.0, 1.0).ok());
  EXPECT_TRUE(CheckNonNegative("x", 0.0).ok());
  EXPECT_FALSE(CheckPositive("x", 0.0).ok());
  EXPECT_TRUE(CheckCount("n", 5, 5, 5).ok());
}

TEST(ConfigTest, ParseHostPort) {
  StatusOr<HostPort> hp = ParseHostPort("listen", "127.0.0.1:50051");
  ASSERT_TRUE(hp.ok());
  EXPECT_EQ(hp->host, "127.0.0.1");
  EXPECT_EQ(hp->port, 50051);
  hp = ParseHostPort("listen", "[::1]:0");
  ASSERT_TRUE(hp.ok());
  EXPECT_EQ(hp->host, "::1");
  EXPECT_EQ(hp->port, 0);
  EXPECT_EQ(ParseHostPort("listen", "localhost").status().message(),
            "listen = \"localhost\" must be HOST:PORT");
  EXPECT_EQ(ParseHostPort("listen", "h:70000").status().message(),
            "listen = \"h:70000\" has a port above 65535");
  EXPECT_FALSE(ParseHostPort("listen", "h:-1").ok());
  EXPECT_FALSE(ParseHostPort("listen", ":80").ok());
  EXPECT_FALSE(ParseHostPort("listen", "::1:80").ok());
  EXPECT_FALSE(ParseHostPort("listen", "h:99999999999").ok());
}

}  // namespace
}  // namespace pace

namespace pace {
namespace {

// Reads back exactly the bytes written (binary, with a NUL and no trailing newline), and names the setting
// and path when the file is missing.
TEST(ConfigTest, ReadSettingFile) {
  const std::string path = std::string(PACE_BINARY_DIR) + "/read_setting_file_test.bin";
  const std::string bytes("line one\nline\0two", 17);
  {
    std::ofstream out(path, std::ios::binary);
    out << bytes;
  }
  StatusOr<std::string> got = ReadSettingFile("tls_cert_file", path);
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  EXPECT_EQ(*got, bytes);
  StatusOr<std::string> missing = ReadSettingFile("tls_cert_file", path + ".missing");
  EXPECT_EQ(missing.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(missing.status().message(), "tls_cert_file \"" + path + ".missing\": no such file");
}

}  // namespace
// SplitFields by hand: every separator ends a field, so empty fields stay and "" is one empty field.
TEST(TextTest, SplitFieldsKeepsEmptyFields) {
  EXPECT_EQ(SplitFields("a:1,b:2", ','), (std::vector<std::string>{"a:1", "b:2"}));
  EXPECT_EQ(SplitFields("a,,b,", ','), (std::vector<std::string>{"a", "", "b", ""}));
  EXPECT_EQ(SplitFields("", ','), (std::vector<std::string>{""}));
  EXPECT_EQ(SplitFields("sync\tr1", '\t'), (std::vector<std::string>{"sync", "r1"}));
}

}  // namespace pace
