// densik-cli and densik-loadtest: usage errors and an unreachable server, without a server.
#include <gtest/gtest.h>

#include <string>

#include "run_command.h"

namespace densik {
namespace {

using testing::RunCommand;

const std::string kCli = DENSIK_CLI;
const std::string kLoadtest = DENSIK_LOADTEST;

TEST(CliUsage, NoSubcommandIsUsageError) {
  EXPECT_EQ(RunCommand(kCli + " 2>/dev/null").exit_code, 2);
}

TEST(CliUsage, HelpExitsZero) {
  const auto r = RunCommand(kCli + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("solve"), std::string::npos);
}

TEST(CliUsage, MissingRequiredOptionIsUsageError) {
  EXPECT_EQ(RunCommand(kCli + " solve --x 1 --y 2 2>/dev/null").exit_code, 2);
}

TEST(CliUsage, BadValuesAreUsageErrors) {
  EXPECT_EQ(RunCommand(kCli + " solve --x 1 --y 2 --theta 0 --avoidance XYZ 2>/dev/null").exit_code,
            2);
  EXPECT_EQ(RunCommand(kCli + " solve --x one --y 2 --theta 0 2>/dev/null").exit_code, 2);
  EXPECT_EQ(RunCommand(kCli + " solve --x 1 --y 2 --theta 0 --map /nonexistent.yaml 2>/dev/null")
                .exit_code,
            2);
  EXPECT_EQ(RunCommand(kCli + " put-map 2>/dev/null").exit_code, 2);
  EXPECT_EQ(RunCommand(kCli + " frobnicate 2>/dev/null").exit_code, 2);
}

TEST(CliUsage, MapAndCirclesExcludeEachOther) {
  const std::string map = std::string(DENSIK_TEST_DATA_DIR) + "/bench/map_1000.yaml";
  EXPECT_EQ(
      RunCommand(kCli + " solve --x 1 --y 2 --theta 0 --map " + map + " --circles 3 2>/dev/null")
          .exit_code,
      2);
}

TEST(CliUsage, UnreachableServerIsUnavailable) {
  // Port 1 on the loopback: nothing listens there.
  const auto r = RunCommand(kCli + " --server 127.0.0.1:1 --timeout 2 --json health 2>/dev/null");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.out.find("UNAVAILABLE"), std::string::npos) << r.out;
  EXPECT_EQ(RunCommand(kCli + " --server 127.0.0.1:1 --timeout 2 solve --x 1 --y 1 --theta 0 "
                              "2>/dev/null")
                .exit_code,
            3);
}

TEST(LoadtestUsage, RequestsOrDurationRequired) {
  EXPECT_EQ(RunCommand(kLoadtest + " --server 127.0.0.1:1 --method ping 2>/dev/null").exit_code, 2);
  EXPECT_EQ(
      RunCommand(kLoadtest + " --method ping --requests 5 --duration 1 2>/dev/null").exit_code, 2);
  EXPECT_EQ(RunCommand(kLoadtest + " --method frob --requests 5 2>/dev/null").exit_code, 2);
}

TEST(LoadtestUsage, UnreachableServerFailsClearly) {
  EXPECT_EQ(
      RunCommand(kLoadtest + " --server 127.0.0.1:1 --method ping --requests 5 --quiet --timeout 1 "
                             "2>/dev/null")
          .exit_code,
      3);
}

}  // namespace
}  // namespace densik
