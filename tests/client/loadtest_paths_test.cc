// densik-loadtest --paths over SolveStream against an in-process server: the benchmark's paths
// with the server following the arm (--follow) or the load tester naming the present states,
// switches recounted from the returned states, the fewest-switches objective against none.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "run_command.h"
#include "test_server.h"

namespace densik {
namespace {

using nlohmann::json;
using testing::RunCommand;
using testing::TestServer;

const std::string kLoadtest = DENSIK_LOADTEST;
const std::string kData = DENSIK_TEST_DATA_DIR;
// Six paths of 40 waypoints over map_1000, two streams, the balanced preset.
const std::string kPaths = "--method stream --paths " + kData +
                           "/bench/paths.csv --max-paths 6 --concurrency 2 --warmup 0 "
                           "--preset balanced --map " +
                           kData + "/bench/map_1000.yaml";

class LoadtestPathsTest : public ::testing::Test {
 protected:
  // Runs the load tester with `args` and returns its report's `paths`; `exit_code` expected.
  json Paths(const std::string& args, int exit_code = 0) {
    const std::string report = (std::filesystem::temp_directory_path() /
                                ("densik-loadtest-paths-" + std::to_string(::getpid()) + ".json"))
                                   .string();
    const auto r = RunCommand(kLoadtest + " --server " + server_.address() + " --quiet --json " +
                              report + " " + kPaths + " " + args);
    EXPECT_EQ(r.exit_code, exit_code) << r.out;
    std::ifstream in(report);
    std::stringstream s;
    s << in.rdbuf();
    std::filesystem::remove(report);
    const json out = json::parse(s.str());
    EXPECT_EQ(out["errors"], 0);
    EXPECT_EQ(out["count"], 240);
    return out["paths"];
  }
  TestServer server_;
};

// Every waypoint is answered, the server's `switches` equals the recount from the states it
// returned (no mismatch), and a converged step is one after a path's first converged answer.
void ExpectConsistent(const json& p) {
  EXPECT_EQ(p["paths"], 6);
  EXPECT_EQ(p["waypoints"], 240);
  EXPECT_EQ(p["switch_mismatches"], 0);
  EXPECT_GT(p["converged"].get<int64_t>(), 0);
  EXPECT_GT(p["converged_steps"].get<int64_t>(), 0);
  EXPECT_LE(p["zero_switch_steps"].get<int64_t>(), p["converged_steps"].get<int64_t>());
  EXPECT_LE(p["minimal_steps"].get<int64_t>(), p["converged_steps"].get<int64_t>());
  EXPECT_LE(p["waypoint_us"]["p50"].get<double>(), p["waypoint_us"]["p99"].get<double>());
}

TEST_F(LoadtestPathsTest, FollowingWithFewestSwitchesSwitchesFarLessThanWithout) {
  const json fewest = Paths("--follow --objective fewest-switches");
  ExpectConsistent(fewest);
  EXPECT_LE(fewest["converged_steps"].get<int64_t>(), fewest["converged"].get<int64_t>() - 1);
  EXPECT_LT(fewest["switches_per_step"].get<double>(), 2.0);  // ~0.9 in the benchmark
  EXPECT_GT(fewest["minimal_steps"].get<int64_t>(), 0);

  const json plain = Paths("--follow");
  ExpectConsistent(plain);
  EXPECT_EQ(plain["minimal_steps"], 0);                      // no fewest-switches search ran
  EXPECT_GT(plain["switches_per_step"].get<double>(), 4.0);  // ~7.3 in the benchmark
  EXPECT_GT(plain["switches_per_step"].get<double>(),
            3.0 * fewest["switches_per_step"].get<double>());
}

// Without --follow the load tester names the present states in every request: the same
// objective, the same figures' bounds.
TEST_F(LoadtestPathsTest, NamingThePresentStatesItselfAlsoSwitchesLittle) {
  const json p = Paths("--objective fewest-switches");
  ExpectConsistent(p);
  EXPECT_LT(p["switches_per_step"].get<double>(), 2.0);
}

// With --current every path starts from it: its first converged answer is a step too.
TEST_F(LoadtestPathsTest, PathsStartFromTheCurrentStates) {
  const json p = Paths("--follow --objective fewest-switches --current " + [] {
    std::string zeros = "0";
    for (int k = 1; k < 17; ++k) zeros += ",0";
    return zeros;
  }());
  ExpectConsistent(p);
  EXPECT_EQ(p["converged_steps"], p["converged"]);
}

// The server checks --current's count: every call fails with INVALID_ARGUMENT (exit 4).
TEST_F(LoadtestPathsTest, TheServerRefusesCurrentStatesOfTheWrongCount) {
  const auto r = RunCommand(kLoadtest + " --server " + server_.address() +
                            " --quiet --method solve --requests 3 --warmup 0 --current 0,0");
  EXPECT_EQ(r.exit_code, 4) << r.out;
  EXPECT_NE(r.out.find("INVALID_ARGUMENT"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace densik
