// densik-cli and densik-loadtest: usage errors and an unreachable server, without a server.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "densik/wire/option_names.h"
#include "run_command.h"

namespace densik {
namespace {

using testing::RunCommand;

const std::string kCli = DENSIK_CLI;
const std::string kLoadtest = DENSIK_LOADTEST;

// The flag names both tools accept (CLI11 checks a flag against them before these run).
// The lists the flags check against are the names the functions map, each to its own value.
TEST(OptionNames, TheFlagsListsAreTheMappedNames) {
  EXPECT_EQ(wire::AvoidanceNames(), (std::vector<std::string>{"NONE", "A", "AB", "ABC"}));
  EXPECT_EQ(wire::SearchPresetNames(), (std::vector<std::string>{"fast", "balanced", "exact"}));
  EXPECT_EQ(wire::SearchModeNames(), (std::vector<std::string>{"greedy", "depth-first", "beam"}));
  std::set<int> avoidances, presets, modes;
  for (const std::string& n : wire::AvoidanceNames()) {
    avoidances.insert(static_cast<int>(wire::AvoidanceFromName(n)));
  }
  for (const std::string& n : wire::SearchPresetNames()) {
    presets.insert(wire::SearchPresetFromName(n));
  }
  for (const std::string& n : wire::SearchModeNames()) modes.insert(wire::SearchModeFromName(n));
  EXPECT_EQ(avoidances.size(), 4u);
  EXPECT_EQ(presets.size(), 3u);
  EXPECT_EQ(modes.size(), 3u);
}

TEST(OptionNames, EachFlagNameMapsToItsValue) {
  EXPECT_EQ(wire::AvoidanceFromName("NONE"), Avoidance::kNone);
  EXPECT_EQ(wire::AvoidanceFromName("A"), Avoidance::kA);
  EXPECT_EQ(wire::AvoidanceFromName("AB"), Avoidance::kAB);
  EXPECT_EQ(wire::AvoidanceFromName("ABC"), Avoidance::kABC);
  EXPECT_EQ(wire::SearchPresetFromName("fast"), v1::SEARCH_PRESET_FAST);
  EXPECT_EQ(wire::SearchPresetFromName("balanced"), v1::SEARCH_PRESET_BALANCED);
  EXPECT_EQ(wire::SearchPresetFromName("exact"), v1::SEARCH_PRESET_EXACT);
  EXPECT_EQ(wire::SearchPresetFromName(""), v1::SEARCH_PRESET_UNSPECIFIED);
  EXPECT_EQ(wire::SearchModeFromName("greedy"), v1::SEARCH_MODE_GREEDY);
  EXPECT_EQ(wire::SearchModeFromName("depth-first"), v1::SEARCH_MODE_DEPTH_FIRST);
  EXPECT_EQ(wire::SearchModeFromName("beam"), v1::SEARCH_MODE_BEAM);
  EXPECT_EQ(wire::SearchModeFromName(""), v1::SEARCH_MODE_UNSPECIFIED);
}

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

// --current must be integers, --objective fewest-switches needs present states, --paths a
// stream: usage errors (exit 2) naming the flag, before any server is dialled (127.0.0.1:1
// would exit 3).
TEST(LoadtestUsage, CurrentObjectiveAndPathsAreChecked) {
  const std::string paths = std::string(DENSIK_TEST_DATA_DIR) + "/bench/paths.csv";
  for (const char* current : {"1,x,2", "1,2.5", "1,,2", "-", "a"}) {
    SCOPED_TRACE(current);
    const auto r = RunCommand(kLoadtest +
                              " --server 127.0.0.1:1 --method solve --requests 5 "
                              "--current " +
                              current + " 2>&1");
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find("--current"), std::string::npos) << r.out;
  }
  for (const std::string& args :
       {std::string("--method solve --requests 5 --objective fewest-switches"),
        std::string("--method solve --requests 5 --objective fewest"),
        "--method solve --paths " + paths, std::string("--method stream --requests 5 --follow"),
        "--method stream --paths " + paths + " --rate 100",
        "--method stream --paths " + paths + " --max-paths 0"}) {
    SCOPED_TRACE(args);
    EXPECT_EQ(RunCommand(kLoadtest + " --server 127.0.0.1:1 " + args + " 2>/dev/null").exit_code,
              2);
  }
  // Well-formed: the flags pass and the missing server is what fails.
  EXPECT_EQ(RunCommand(kLoadtest +
                       " --server 127.0.0.1:1 --timeout 1 --quiet --method stream "
                       "--paths " +
                       paths + " --follow --current 0,-1 2>/dev/null")
                .exit_code,
            3);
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
