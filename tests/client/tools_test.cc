// densik-cli and densik-loadtest (the built binaries) against an in-process server: output,
// JSON, figures and exit codes; a short load test of every method with zero errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "../common/tcp_sockets.h"
#include "../io/map_test_images.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_digest.h"
#include "map_corpus.h"
#include "run_command.h"
#include "test_server.h"

namespace densik {
namespace {

using nlohmann::json;
using testing::RunCommand;
using testing::TestServer;

const std::string kCli = DENSIK_CLI;
const std::string kLoadtest = DENSIK_LOADTEST;
const std::string kMap = std::string(DENSIK_TEST_DATA_DIR) + "/bench/map_1000.yaml";

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("densik-client-test-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ToolsTest : public ::testing::Test {
 protected:
  std::string Cli(const std::string& args) {
    return kCli + " --server " + server_.address() + " " + args;
  }
  TestServer server_;
};

TEST_F(ToolsTest, CliSolveHumanReadable) {
  const auto r = RunCommand(Cli("solve --x 10 --y 3 --theta 0.5"));
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("outcome     CONVERGED"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("states"), std::string::npos);
  EXPECT_NE(r.out.find("end pose"), std::string::npos);
}

TEST_F(ToolsTest, CliSolveJsonWithMapAndFigure) {
  const std::string svg = TempPath("arm.svg");
  const auto r = RunCommand(
      Cli("--json solve --x 8 --y 4 --theta 1.0 --map " + kMap + " --avoidance ABC --svg " + svg));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json out = json::parse(r.out);
  EXPECT_EQ(out["status"], "OK");
  ASSERT_EQ(out["states"].size(), 17u);
  ASSERT_EQ(out["frames"].size(), 17u);
  EXPECT_EQ(out["map_id"], GridDigestHex(io::LoadMapServerMap(kMap)));
  EXPECT_TRUE(out["map_uploaded"].get<bool>());
  const json& end = out["end_effector"];
  EXPECT_DOUBLE_EQ(end["x"].get<double>(), out["frames"].back()["x"].get<double>());
  const double dx = end["x"].get<double>() - 8, dy = end["y"].get<double>() - 4;
  EXPECT_LE(out["error"].get<double>() + 1e-12,
            std::sqrt(dx * dx + dy * dy) + std::sqrt(0.1) * 3.15);
  EXPECT_TRUE(out.contains("outcome"));
  const std::string figure = Slurp(svg);
  EXPECT_NE(figure.find("<svg"), std::string::npos);
  EXPECT_NE(figure.find("<polyline"), std::string::npos);
  EXPECT_NE(figure.find("<rect"), std::string::npos);
  std::filesystem::remove(svg);
}

TEST_F(ToolsTest, CliSolveWithCircles) {
  const auto r =
      RunCommand(Cli("--json solve --x 12 --y 2 --theta 0 --circles 10 --seed 1001 "
                     "--inline --avoidance AB"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json out = json::parse(r.out);
  EXPECT_FALSE(out["map_uploaded"].get<bool>());  // inline: nothing to upload
  EXPECT_EQ(server_.maps(), 0u);
}

TEST_F(ToolsTest, CliServerErrorsExitFour) {
  const auto r =
      RunCommand(Cli("--json solve --x 1 --y 1 --theta 0 --manipulator paper-99 "
                     "2>/dev/null"));
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_EQ(json::parse(r.out)["status"], "NOT_FOUND");
  EXPECT_EQ(RunCommand(Cli("info --manipulator nope 2>/dev/null")).exit_code, 4);
}

TEST_F(ToolsTest, CliInfoHealthPutMap) {
  const auto info = RunCommand(Cli("--json info"));
  ASSERT_EQ(info.exit_code, 0);
  const json m = json::parse(info.out)["manipulators"];
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0]["name"], "paper-17");
  EXPECT_EQ(m[0]["modules"].size(), 17u);
  const auto text = RunCommand(Cli("info"));
  EXPECT_NE(text.out.find("paper-17 (default): 17 modules"), std::string::npos) << text.out;

  const auto health = RunCommand(Cli("health"));
  EXPECT_EQ(health.exit_code, 0);
  EXPECT_NE(health.out.find("SERVING"), std::string::npos);

  const auto put = RunCommand(Cli("--json put-map " + kMap));
  ASSERT_EQ(put.exit_code, 0) << put.out;
  const json p = json::parse(put.out);
  EXPECT_TRUE(p["digest_matches"].get<bool>());
  EXPECT_FALSE(p["already_present"].get<bool>());
  EXPECT_EQ(server_.maps(), 1u);
  EXPECT_NE(RunCommand(Cli("put-map " + kMap)).out.find("already present"), std::string::npos);
}

TEST_F(ToolsTest, CliPutMapOfARotatedPngMap) {
  // The corpus's Nav2 test map (PNG in a sub-folder, yaw 1.0) with a 4 x 2 image written here:
  // black, white / white, black.
  const std::filesystem::path dir = TempPath("png-map");
  std::filesystem::create_directories(dir / "test");
  std::filesystem::copy_file(std::string(DENSIK_TEST_DATA_DIR) + "/maps/nav2_testmap.yaml",
                             dir / "nav2_testmap.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  test::WritePng(dir / "test" / "testmap.png",
                 test::PngSpec(2, 2, PNG_COLOR_TYPE_GRAY, 8, {0, 255, 255, 0}));
  const std::string yaml = (dir / "nav2_testmap.yaml").string();
  const auto put = RunCommand(Cli("--json put-map " + yaml));
  ASSERT_EQ(put.exit_code, 0) << put.out;
  const json p = json::parse(put.out);
  EXPECT_TRUE(p["digest_matches"].get<bool>());
  const OccupancyGrid grid = io::LoadMapServerMap(yaml);
  EXPECT_EQ(grid.yaw(), 1.0);
  EXPECT_EQ(grid.cells(), (std::vector<uint8_t>{0, 1, 1, 0}));
  EXPECT_EQ(p["map_id"], GridDigestHex(grid));
  EXPECT_EQ(server_.maps(), 1u);
  std::filesystem::remove_all(dir);
}

Pose2 PoseOf(const json& j) {
  return Pose2(j["x"].get<double>(), j["y"].get<double>(), j["theta"].get<double>());
}

// Every corpus map (written by other projects, images generated) registered with put-map, then
// solved over from a base inside the map; each answer's end pose re-computed from its states and
// its collisions checked against the image's pixels.
TEST_F(ToolsTest, CliPutMapOfEveryCorpusMapAndSolvesOverItAreRight) {
  const std::filesystem::path corpus = std::filesystem::path(DENSIK_TEST_DATA_DIR) / "maps";
  const std::filesystem::path dir = TempPath("corpus");
  const Manipulator paper = MakePaperManipulator(17);
  int free = 0, blocked = 0;
  for (size_t m = 0; m < test::MapCorpus().size(); ++m) {
    const test::CorpusMap& map = test::MapCorpus()[m];
    SCOPED_TRACE(map.yaml);
    const std::vector<uint8_t> grey = test::RoomPixels(m);
    const std::string yaml =
        test::WriteCorpusMap(corpus, dir / std::to_string(m), map, grey).string();
    const auto put = RunCommand(Cli("--json put-map " + yaml));
    ASSERT_EQ(put.exit_code, 0) << put.out;
    EXPECT_EQ(json::parse(put.out)["map_id"], GridDigestHex(io::LoadMapServerMap(yaml)));
    // The base at the map's centre, facing along the map's x axis turned by 0.3 rad.
    const double half_w = 0.5 * test::kCorpusWidth * map.resolution;
    const double half_h = 0.5 * test::kCorpusHeight * map.resolution;
    const double c = std::cos(map.yaw), s = std::sin(map.yaw);
    const Pose2 base(map.origin_x + c * half_w - s * half_h, map.origin_y + s * half_w + c * half_h,
                     map.yaw + 0.3);
    const Manipulator arm(paper.name(), paper.modules(), base);
    for (int k = 0; k < 6; ++k) {
      const Pose2 target = base * Pose2(4.0 + 2.0 * k, 2.0 - 0.7 * k, 0.4 * k - 1.0);
      char args[256];
      std::snprintf(args, sizeof args,
                    "--json solve --map %s --base %.17g,%.17g,%.17g --x %.17g --y %.17g "
                    "--theta %.17g",
                    yaml.c_str(), base.x(), base.y(), base.theta(), target.x(), target.y(),
                    target.theta());
      const auto solved = RunCommand(Cli(args));
      ASSERT_EQ(solved.exit_code, 0) << solved.out;
      const json answer = json::parse(solved.out);
      const std::vector<int> states = answer["states"].get<std::vector<int>>();
      ASSERT_EQ(states.size(), 17u);
      const Pose2 end = arm.EndEffector(states);
      const Pose2 reported = PoseOf(answer["end_effector"]);
      EXPECT_NEAR(end.x(), reported.x(), 1e-9) << "target " << k;
      EXPECT_NEAR(end.y(), reported.y(), 1e-9) << "target " << k;
      EXPECT_NEAR(std::remainder(end.theta() - reported.theta(), 2 * M_PI), 0, 1e-9);
      const bool collides = test::SampledCollision(arm, states, grey, map);
      EXPECT_EQ(answer["collision_free"].get<bool>(), !collides) << "target " << k;
      free += !collides;
      blocked += collides;
    }
  }
  EXPECT_EQ(server_.maps(), test::MapCorpus().size());
  EXPECT_GT(free, 0);
  EXPECT_GT(blocked, 0);  // the walls and discs stop some answers: the check has teeth
  std::filesystem::remove_all(dir);
}

// A controller's query from the shell: the present states, the fewest switches from them.
TEST_F(ToolsTest, CliSolveFromThePresentStatesWithTheFewestSwitches) {
  const std::vector<int> present(17, 2);
  std::string current;
  for (int s : present) {
    if (!current.empty()) current.push_back(',');
    current.append(std::to_string(s));
  }
  const auto r =
      RunCommand(Cli("--json solve --x 15.5 --y 1 --theta 0.2 --preset exact "
                     "--time-budget-ms 1000 --fewest-switches --current " +
                     current));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json answer = json::parse(r.out);
  const std::vector<int> states = answer["states"].get<std::vector<int>>();
  ASSERT_EQ(states.size(), 17u);
  int switches = 0;
  for (size_t i = 0; i < states.size(); ++i) switches += states[i] != present[i];
  EXPECT_EQ(answer["switches"].get<int>(), switches);
  EXPECT_TRUE(answer["switches_minimal"].get<bool>());
  EXPECT_TRUE(answer["converged"].get<bool>());
  const auto text = RunCommand(Cli("solve --x 15.5 --y 1 --theta 0.2 --current " + current));
  EXPECT_NE(text.out.find("switches    "), std::string::npos) << text.out;
  // The objective needs the present states: the server names the missing field.
  const auto missing = RunCommand(Cli("solve --x 15.5 --y 1 --theta 0.2 --fewest-switches 2>&1"));
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.out.find("current_states"), std::string::npos) << missing.out;
}

TEST_F(ToolsTest, CliHealthOfStoppedServerIsUnavailable) {
  const std::string address = server_.address();
  server_.Stop();
  EXPECT_EQ(RunCommand(kCli + " --server " + address + " --timeout 2 health 2>/dev/null").exit_code,
            3);
}

// Runs the load tester and returns its JSON report.
json LoadTest(const std::string& address, const std::string& args) {
  const std::string report = TempPath("loadtest.json");
  const auto r =
      RunCommand(kLoadtest + " --server " + address + " --quiet --json " + report + " " + args);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  json out = json::parse(Slurp(report));
  std::filesystem::remove(report);
  return out;
}

// The latency figure: a percentile axis on a log scale of 1/(1-p) (its labels at 90 %, 99 %,
// 99.9 %), a curve per method, and the marked percentiles equal to the report's (to the
// 0.1 us the tooltip is written with).
void ExpectLatencyFigure(const std::string& figure, const json& report) {
  EXPECT_NE(figure.find("<svg"), std::string::npos);
  for (const char* label : {">0%<", ">90%<", ">99%<", ">99.9%<"}) {
    EXPECT_NE(figure.find(label), std::string::npos) << label;
  }
  size_t curves = 0;
  for (size_t at = figure.find("class=\"curve\""); at != std::string::npos;
       at = figure.find("class=\"curve\"", at + 1)) {
    ++curves;
  }
  EXPECT_EQ(curves, 2u);  // the method and Ping
  for (const auto& [mark, key] : {std::pair{"p50 ", "p50"}, {"p90 ", "p90"}, {"p99 ", "p99"}}) {
    const size_t at = figure.find(std::string("<title>") + mark);
    ASSERT_NE(at, std::string::npos) << mark;
    const double plotted = std::stod(figure.substr(at + 7 + std::string(mark).size()));
    EXPECT_NEAR(plotted, report["latency_us"][key].get<double>(), 0.051) << mark;
  }
}

TEST_F(ToolsTest, LoadtestSolveByIdWithPingComparison) {
  const std::string svg = TempPath("hist.svg");
  const json out = LoadTest(server_.address(),
                            "--method solve --concurrency 4 --requests 300 "
                            "--warmup 20 --map " +
                                kMap + " --compare-ping --svg " + svg);
  EXPECT_EQ(out["method"], "solve");
  EXPECT_EQ(out["count"], 300);
  EXPECT_EQ(out["errors"], 0);
  EXPECT_EQ(out["codes"]["OK"], 300);
  EXPECT_GT(out["rps"].get<double>(), 0);
  const json& l = out["latency_us"];
  EXPECT_LE(l["min"].get<double>(), l["p50"].get<double>());
  EXPECT_LE(l["p50"].get<double>(), l["p90"].get<double>());
  EXPECT_LE(l["p90"].get<double>(), l["p99"].get<double>());
  EXPECT_LE(l["p99"].get<double>(), l["p999"].get<double>());
  EXPECT_LE(l["p999"].get<double>(), l["max"].get<double>());
  int64_t binned = 0;
  for (const json& bin : out["histogram"]) binned += bin["count"].get<int64_t>();
  EXPECT_EQ(binned, 300);
  EXPECT_EQ(out["ping"]["count"], 300);
  EXPECT_EQ(out["ping"]["errors"], 0);
  EXPECT_GT(out["ratio"]["p50"].get<double>(), 0);
  ExpectLatencyFigure(Slurp(svg), out);
  std::filesystem::remove(svg);
  EXPECT_EQ(server_.maps(), 1u);
}

// --compare-recovery: the same prebuilt calls without recovery, alternating in the same run,
// beside Ping; no call needed recovering (the map was put on the server before).
TEST_F(ToolsTest, LoadtestComparesTheRecoveringPathWithTheOldOne) {
  const json out = LoadTest(server_.address(),
                            "--method batch --concurrency 2 --requests 20 --batch-size 50 "
                            "--warmup 2 --rounds 4 --map " +
                                kMap + " --compare-recovery --compare-ping");
  EXPECT_EQ(out["count"], 20);
  EXPECT_EQ(out["errors"], 0);
  EXPECT_EQ(out["recoveries"]["calls"], 0);
  EXPECT_EQ(out["recoveries"]["map_uploads"], 0);
  EXPECT_EQ(out["unrecovered"]["method"], "batch (no recovery)");
  EXPECT_EQ(out["unrecovered"]["count"], 20);
  EXPECT_EQ(out["unrecovered"]["errors"], 0);
  EXPECT_EQ(out["unrecovered"]["targets"], 20 * 50);
  EXPECT_GT(out["ratio_to_unrecovered"]["p50"].get<double>(), 0);
  EXPECT_EQ(out["ping"]["count"], 20);
  EXPECT_GT(out["ratio"]["p50"].get<double>(), 0);
}

TEST_F(ToolsTest, LoadtestEveryMethodWithoutErrors) {
  const std::string targets = std::string(DENSIK_TEST_DATA_DIR) + "/bench/targets.csv";
  for (const std::string& args :
       {std::string("--method ping --concurrency 8 --requests 400"),
        "--method solve --concurrency 2 --requests 100 --map-inline " + kMap,
        "--method batch --concurrency 2 --requests 6 --batch-size 200 --circles 10 --targets " +
            targets,
        std::string("--method stream --concurrency 3 --requests 150"),
        std::string("--method solve --rate 400 --concurrency 8 --duration 0.5"),
        std::string("--method stream --rate 300 --concurrency 2 --requests 60")}) {
    SCOPED_TRACE(args);
    const json out = LoadTest(server_.address(), args + " --warmup 5");
    EXPECT_EQ(out["errors"], 0);
    EXPECT_GT(out["count"].get<int64_t>(), 0);
    if (out["method"] == "batch") {
      EXPECT_EQ(out["targets"], 6 * 200);
    }
  }
}

// --connections N spreads the calls over N connections: the server sees N while the load runs
// (sampled every 2 ms, the most seen at once), and every call of every method succeeds.
TEST_F(ToolsTest, LoadtestSpreadsCallsOverConnections) {
  for (const std::string method : {"solve", "stream"}) {
    SCOPED_TRACE(method);
    std::atomic<bool> done{false};
    std::atomic<int> most{0};
    std::thread sampler([&] {
      while (!done) {
        most = std::max(most.load(), testing::EstablishedTcpConnections(server_.port(), -1));
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
    });
    const json out = LoadTest(server_.address(), "--method " + method +
                                                     " --connections 3 --concurrency 6 "
                                                     "--requests 300 --warmup 12 --map " +
                                                     kMap);
    done = true;
    sampler.join();
    EXPECT_EQ(out["connections"], 3);
    EXPECT_EQ(out["count"], 300);
    EXPECT_EQ(out["errors"], 0);
    EXPECT_EQ(most.load(), 3);
  }
}

}  // namespace
}  // namespace densik
