// densik-server holding arms read from manipulator description files (--manipulator-file):
// the paper's arm as a file answers as the built-in one, the decimetre arm answers scaled
// queries with the unit arm's states, every example solves with answers checked by core's
// forward kinematics and collision test, GetManipulator reports the arm's settings, bad
// files and duplicate names are refused, and a request's base moves the arm.
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "../common/rigid_motion.h"
#include "densik/collision.h"
#include "densik/io/file_error.h"
#include "densik/io/manipulator_file.h"
#include "test_support.h"

namespace densik::test {
namespace {

const std::filesystem::path kExamples = DENSIK_EXAMPLES_DIR;

std::vector<std::string> ExampleFiles() {
  std::vector<std::string> files;
  for (const char* name : {"paper-17.yaml", "paper-17-decimetre.yaml", "binary-12.yaml",
                           "mixed-prismatic-revolute.yaml", "truss-8.yaml"}) {
    files.push_back((kExamples / name).string());
  }
  return files;
}

// The benchmark's targets, every 7th (1,200 of them).
std::vector<Pose2> SomeBenchTargets() {
  std::vector<Pose2> all = BenchTargets(), some;
  for (size_t k = 0; k < all.size(); k += 7) some.push_back(all[k]);
  return some;
}

v1::OccupancyGrid WireGrid(const OccupancyGrid& grid) { return ToWire(grid); }

class ManipulatorFilesTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server::ServerConfig config = TestConfig();
    config.manipulators = {"paper-17"};
    config.manipulator_files = ExampleFiles();
    server_ = StartServer(config).release();
    stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())).release();
  }
  static void TearDownTestSuite() {
    delete stub_;
    delete server_;
  }

  static v1::SolveBatchResponse Batch(const std::string& manipulator,
                                      const std::vector<Pose2>& targets, const OccupancyGrid* grid,
                                      v1::SearchPreset preset) {
    v1::SolveBatchRequest request;
    request.set_manipulator(manipulator);
    for (const Pose2& t : targets) ToWire(t, request.add_targets());
    if (grid != nullptr) *request.mutable_grid() = WireGrid(*grid);
    request.mutable_options()->set_preset(preset);
    // The answers are compared: no search may be cut by the time budget on a slow build.
    request.mutable_options()->set_time_budget_ms(1000);
    v1::SolveBatchResponse response;
    const grpc::Status s = stub_->SolveBatch(Context(120).get(), request, &response);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return response;
  }

  static server::Server* server_;
  static v1::InverseKinematics::Stub* stub_;
};
server::Server* ManipulatorFilesTest::server_ = nullptr;
v1::InverseKinematics::Stub* ManipulatorFilesTest::stub_ = nullptr;

std::vector<int> States(const v1::SolveResponse& r) {
  return {r.states().begin(), r.states().end()};
}

TEST_F(ManipulatorFilesTest, PaperFileAnswersExactlyAsTheBuiltInArm) {
  const std::vector<Pose2> targets = SomeBenchTargets();
  const OccupancyGrid grid = BenchMap(0);
  for (v1::SearchPreset preset : {v1::SEARCH_PRESET_FAST, v1::SEARCH_PRESET_BALANCED}) {
    for (const OccupancyGrid* g : {static_cast<const OccupancyGrid*>(nullptr), &grid}) {
      const v1::SolveBatchResponse built_in = Batch("paper-17", targets, g, preset);
      const v1::SolveBatchResponse file = Batch("paper-17-file", targets, g, preset);
      ASSERT_EQ(built_in.results_size(), static_cast<int>(targets.size()));
      ASSERT_EQ(file.results_size(), built_in.results_size());
      for (int k = 0; k < built_in.results_size(); ++k) {
        ASSERT_EQ(States(file.results(k)), States(built_in.results(k))) << "target " << k;
        EXPECT_EQ(file.results(k).outcome(), built_in.results(k).outcome());
        EXPECT_EQ(file.results(k).error(), built_in.results(k).error());
      }
    }
  }
}

TEST_F(ManipulatorFilesTest, DecimetreArmAnswersScaledTargetsWithTheUnitArmsStates) {
  const std::vector<Pose2> targets = SomeBenchTargets();
  const OccupancyGrid grid = BenchMap(0);
  std::vector<Pose2> scaled;
  for (const Pose2& t : targets) scaled.emplace_back(0.1 * t.x(), 0.1 * t.y(), t.theta());
  const OccupancyGrid scaled_grid(0.1 * grid.origin(), 0.1 * grid.resolution(), grid.width(),
                                  grid.height(), grid.cells(), false);
  const v1::SolveBatchResponse unit = Batch("paper-17", targets, &grid, v1::SEARCH_PRESET_FAST);
  const v1::SolveBatchResponse small =
      Batch("paper-17-decimetre", scaled, &scaled_grid, v1::SEARCH_PRESET_FAST);
  ASSERT_EQ(small.results_size(), unit.results_size());
  const Manipulator arm =
      io::ReadManipulatorFile(kExamples / "paper-17-decimetre.yaml").arm.manipulator;
  int same = 0;
  for (int k = 0; k < unit.results_size(); ++k) {
    const v1::SolveResponse& r = small.results(k);
    same += States(r) == States(unit.results(k));
    // Independently: core's forward kinematics and collision test, the arm's tolerance 0.02
    // and L^2 0.001.
    const std::vector<int> states = States(r);
    const Pose2 end = arm.ForwardKinematics(states).back();
    EXPECT_NEAR(r.end_effector().x(), end.x(), 1e-9);
    EXPECT_NEAR(r.end_effector().y(), end.y(), 1e-9);
    EXPECT_NEAR(r.error(), PoseError(end, scaled[static_cast<size_t>(k)], 0.001), 1e-12);
    const bool collision_free = FirstCollidingModule(scaled_grid, arm, states) < 0;
    EXPECT_EQ(r.collision_free(), collision_free);
    EXPECT_EQ(r.converged(), collision_free && r.error() <= 0.02 + 1e-15);
  }
  // Scaling by 0.1 is not exact in binary: a candidate on a density cell's edge or a score tie
  // may fall the other way now and then.
  EXPECT_GE(same, unit.results_size() * 99 / 100);
}

// A configuration of every example arm, its end pose the target: converged, checked by core.
TEST_F(ManipulatorFilesTest, EveryExampleSolvesItsOwnConfigurations) {
  for (const std::string& file : ExampleFiles()) {
    const io::ManipulatorFile read = io::ReadManipulatorFile(file);
    const Manipulator& arm = read.arm.manipulator;
    std::vector<int> states(static_cast<size_t>(arm.num_modules()));
    for (int i = 0; i < arm.num_modules(); ++i) {
      states[static_cast<size_t>(i)] = (i * 7 + 1) % static_cast<int>(arm.module(i).states.size());
    }
    const Pose2 target = arm.EndEffector(states);
    v1::SolveRequest request;
    request.set_manipulator(arm.name());
    ToWire(target, request.mutable_target());
    request.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
    request.mutable_options()->set_time_budget_ms(900);
    v1::SolveResponse r;
    const grpc::Status s = stub_->Solve(Context().get(), request, &r);
    ASSERT_TRUE(s.ok()) << file << ": " << s.error_message();
    EXPECT_TRUE(r.converged()) << file;
    const std::vector<Pose2> frames = arm.ForwardKinematics(States(r));
    ASSERT_EQ(r.frames_size(), 3 * arm.num_modules());
    EXPECT_NEAR(r.end_effector().x(), frames.back().x(), 1e-9) << file;
    EXPECT_NEAR(r.end_effector().y(), frames.back().y(), 1e-9) << file;
    const double error = PoseError(frames.back(), target, read.arm.settings.length_scale_squared);
    EXPECT_NEAR(r.error(), error, 1e-12) << file;
    EXPECT_LE(error, read.arm.settings.tolerance) << file;
  }
}

TEST_F(ManipulatorFilesTest, GetManipulatorReportsUnitsBaseGridToleranceAndSectors) {
  v1::GetManipulatorRequest request;
  request.set_name("paper-17-decimetre");
  v1::Manipulator m;
  ASSERT_TRUE(stub_->GetManipulator(Context().get(), request, &m).ok());
  EXPECT_EQ(m.length_unit(), "m");
  EXPECT_NEAR(m.density_grid().cell_size(), 0.01, 1e-15);
  EXPECT_EQ(m.density_grid().orientation_bins(), 60);
  EXPECT_NEAR(m.default_tolerance(), 0.02, 1e-15);
  EXPECT_NEAR(m.sector_arms().b_arm(), 0.01, 1e-15);
  EXPECT_NEAR(m.sector_arms().c_arm(), 0.02, 1e-15);
  EXPECT_NEAR(m.length_scale_squared(), 0.001, 1e-15);
  EXPECT_NEAR(m.reach(), 1.7, 1e-12);
  EXPECT_EQ(m.base().x(), 0.0);
  EXPECT_FALSE(m.is_default());

  v1::ListManipulatorsResponse list;
  ASSERT_TRUE(stub_->ListManipulators(Context().get(), {}, &list).ok());
  ASSERT_EQ(list.manipulators_size(), 6);
  EXPECT_EQ(list.manipulators(0).name(), "paper-17");
  EXPECT_TRUE(list.manipulators(0).is_default());
  EXPECT_EQ(list.manipulators(0).length_unit(), "");
  EXPECT_EQ(list.manipulators(0).default_tolerance(), 0.2);
  EXPECT_EQ(list.manipulators(0).density_grid().cell_size(), 0.1);
  for (int k = 1; k < list.manipulators_size(); ++k) {
    EXPECT_EQ(list.manipulators(k).length_unit(), "m");
    EXPECT_FALSE(list.manipulators(k).is_default());
  }
}

// The decimetre arm's own tolerance applies when a request sets none: a target 0.05 beyond the
// arm's reach converges for the paper arm's 0.2 but not for the small arm's 0.02.
TEST_F(ManipulatorFilesTest, AnUnsetToleranceIsTheManipulatorsDefault) {
  v1::SolveRequest request;
  request.set_manipulator("paper-17-decimetre");
  ToWire(Pose2(1.75, 0.0, 0.0), request.mutable_target());
  request.mutable_options()->set_preset(v1::SEARCH_PRESET_FAST);
  v1::SolveResponse r;
  ASSERT_TRUE(stub_->Solve(Context().get(), request, &r).ok());
  EXPECT_GT(r.error(), 0.02);
  EXPECT_LT(r.error(), 0.2);
  EXPECT_FALSE(r.converged());
  request.mutable_options()->set_tolerance(0.2);
  ASSERT_TRUE(stub_->Solve(Context().get(), request, &r).ok());
  EXPECT_TRUE(r.converged());
}

TEST(ManipulatorFilesConfigTest, DefaultManipulatorIsChosenAndListedFirst) {
  server::ServerConfig config = TestConfig();
  config.manipulators = {};
  config.manipulator_files = {(kExamples / "truss-8.yaml").string(),
                              (kExamples / "binary-12.yaml").string()};
  EXPECT_EQ(server::ConfiguredArms(config).front().manipulator.name(), "truss-8");
  config.default_manipulator = "binary-12";
  auto server = StartServer(config);
  auto stub = v1::InverseKinematics::NewStub(Connect(server->port()));
  v1::ListManipulatorsResponse list;
  ASSERT_TRUE(stub->ListManipulators(Context().get(), {}, &list).ok());
  ASSERT_EQ(list.manipulators_size(), 2);
  EXPECT_EQ(list.manipulators(0).name(), "binary-12");
  EXPECT_TRUE(list.manipulators(0).is_default());
  v1::SolveRequest request;  // no manipulator named: the default
  ToWire(Pose2(0.5, 0.1, 0.0), request.mutable_target());
  v1::SolveResponse r;
  ASSERT_TRUE(stub->Solve(Context().get(), request, &r).ok());
  EXPECT_EQ(r.states_size(), 12);
  config.default_manipulator = "paper-17";
  EXPECT_THROW(server::ConfiguredArms(config), std::invalid_argument);
}

std::filesystem::path WriteFile(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("densik-" + std::to_string(::getpid()) + "-" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(ManipulatorFilesConfigTest, DuplicateNamesAreRefusedNamingTheFileAndLine) {
  server::ServerConfig config;
  config.manipulators = {"paper-17"};
  const std::filesystem::path clash =
      WriteFile("clash.yaml",
                "name: paper-17\nmodules:\n  - {kind: revolute, length: 1, "
                "angles: [-0.3, 0, 0.3]}\n");
  config.manipulator_files = {clash.string()};
  try {
    server::ConfiguredArms(config);
    ADD_FAILURE() << "a file named like a built-in arm was accepted";
  } catch (const io::FileError& e) {
    EXPECT_EQ(e.where().line, 1);
    EXPECT_EQ(e.key(), "name");
    EXPECT_NE(std::string(e.what()).find(clash.string() + ":1:"), std::string::npos) << e.what();
  }
  config.manipulators = {};
  config.manipulator_files = {(kExamples / "truss-8.yaml").string(),
                              (kExamples / "truss-8.yaml").string()};
  EXPECT_THROW(server::ConfiguredArms(config), io::FileError);
  config.manipulator_files = {};
  config.manipulators = {"paper-5", "paper-5"};
  EXPECT_THROW(server::ConfiguredArms(config), std::invalid_argument);
  std::filesystem::remove(clash);
}

TEST(ManipulatorFilesConfigTest, ADensityGridOverTheLimitIsRefusedBeforeBuilding) {
  server::ServerConfig config;
  config.manipulators = {};
  config.manipulator_files = {(kExamples / "paper-17.yaml").string()};
  config.max_density_bytes = 1 << 20;
  try {
    server::ConfiguredArms(config);
    ADD_FAILURE() << "a grid over --max-density-bytes was accepted";
  } catch (const io::FileError& e) {
    EXPECT_NE(std::string(e.what()).find("paper-17.yaml"), std::string::npos) << e.what();
  }
}

// The binary: a bad file ends the process at start, non-zero, with the file, line and key.
TEST(ManipulatorFilesConfigTest, ServerExitsOnABadFileNamingFileLineAndKey) {
  const std::filesystem::path bad =
      WriteFile("bad.yaml", "name: bad\nmodules:\n  - kind: bogus\n    length: 1\n");
  const std::filesystem::path out = bad.string() + ".out";
  const std::string command = std::string(DENSIK_SERVER_BINARY) +
                              " --listen 127.0.0.1:0 --metrics '' --manipulator-file " +
                              bad.string() + " > " + out.string() + " 2>&1";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  std::stringstream text;
  text << std::ifstream(out).rdbuf();
  EXPECT_NE(text.str().find(bad.string() + ":3:"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("modules[0].kind"), std::string::npos) << text.str();
  std::filesystem::remove(bad);
  std::filesystem::remove(out);
}

}  // namespace
}  // namespace densik::test

namespace densik::test {
namespace {

class MovingBaseTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = StartServer().release();
    stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())).release();
  }
  static void TearDownTestSuite() {
    delete stub_;
    delete server_;
  }
  static server::Server* server_;
  static v1::InverseKinematics::Stub* stub_;
};
server::Server* MovingBaseTest::server_ = nullptr;
v1::InverseKinematics::Stub* MovingBaseTest::stub_ = nullptr;

// Checks an answer from the base `base` without the server's code: core's forward kinematics
// of an arm built there, eq. 15, core's collision test.
void ExpectAnswerFromBase(const v1::SolveResponse& r, const Pose2& base, const Pose2& target,
                          const OccupancyGrid& grid) {
  const Manipulator paper = MakePaperManipulator(17);
  const Manipulator arm(paper.name(), paper.modules(), base);
  const std::vector<int> states(r.states().begin(), r.states().end());
  const std::vector<Pose2> frames = arm.ForwardKinematics(states);
  ASSERT_EQ(r.frames_size(), 3 * 17);
  for (size_t k = 0; k < frames.size(); ++k) {
    EXPECT_NEAR(r.frames(static_cast<int>(3 * k)), frames[k].x(), 1e-9);
    EXPECT_NEAR(r.frames(static_cast<int>(3 * k + 1)), frames[k].y(), 1e-9);
  }
  EXPECT_NEAR(r.end_effector().x(), frames.back().x(), 1e-9);
  EXPECT_NEAR(r.end_effector().y(), frames.back().y(), 1e-9);
  EXPECT_NEAR(r.error(), PoseError(frames.back(), target, 0.1), 1e-12);
  EXPECT_EQ(r.collision_free(), FirstCollidingModule(grid, arm, states) < 0);
}

TEST_F(MovingBaseTest, BaseTargetAndGridMovedTogetherGiveTheSameStates) {
  // The benchmark map's cells on a grid of binary fractions, so that moving it is exact.
  const OccupancyGrid bench = BenchMap(1);
  const OccupancyGrid grid(Eigen::Vector2d(-1.0, -2.0), 0.125, bench.width(), bench.height(),
                           bench.cells(), false);
  const std::vector<Pose2> all = BenchTargets();
  // The benchmark's targets lie on density cell edges, where a rounding of the moved target
  // (1e-16) picks the neighbouring cell: moved off the edges, only the motion is tested.
  std::vector<Pose2> targets;
  for (size_t k = 0; k < all.size(); k += 41) {
    targets.emplace_back(all[k].x() + 0.0123, all[k].y() + 0.0371, all[k].theta() + 0.0017);
  }
  // Quarter turns (the cells permuted, no yaw) and other angles (the grid turned by its yaw).
  std::vector<std::pair<Pose2, OccupancyGrid>> motions;
  for (int quarter_turns : {0, 1, 2, 3}) {
    motions.emplace_back(Pose2(3.5, -2.0, quarter_turns * std::numbers::pi / 2.0),
                         QuarterTurned(grid, quarter_turns, 3.5, -2.0));
  }
  for (const Pose2& motion : {Pose2(1.25, 0.5, 0.8), Pose2(-6.0, 2.0, -2.4)}) {
    motions.emplace_back(motion, RigidlyMoved(grid, motion));
  }
  int same = 0, compared = 0;
  for (const auto& [motion, moved_grid] : motions) {
    // The greedy pass: the presets that search further stop at a wall-clock budget.
    for (v1::SearchPreset preset : {v1::SEARCH_PRESET_FAST}) {
      v1::SolveBatchRequest at_origin, moved;
      *at_origin.mutable_grid() = WireGrid(grid);
      *moved.mutable_grid() = WireGrid(moved_grid);
      ToWire(motion, moved.mutable_base());
      for (const Pose2& t : targets) {
        ToWire(t, at_origin.add_targets());
        ToWire(motion * t, moved.add_targets());
      }
      at_origin.mutable_options()->set_preset(preset);
      moved.mutable_options()->set_preset(preset);
      v1::SolveBatchResponse a, b;
      ASSERT_TRUE(stub_->SolveBatch(Context(120).get(), at_origin, &a).ok());
      ASSERT_TRUE(stub_->SolveBatch(Context(120).get(), moved, &b).ok());
      ASSERT_EQ(a.results_size(), b.results_size());
      for (int k = 0; k < a.results_size(); ++k) {
        if (States(a.results(k)) == States(b.results(k))) {
          ++same;
          EXPECT_EQ(a.results(k).outcome(), b.results(k).outcome());
        } else {
          std::printf("motion (%g, %g, %g), preset %d, target %d: other states\n", motion.x(),
                      motion.y(), motion.theta(), static_cast<int>(preset), k);
        }
        ++compared;
        ExpectAnswerFromBase(b.results(k), motion, motion * targets[static_cast<size_t>(k)],
                             moved_grid);
      }
    }
  }
  // A moved target differs from the original's motion by rounding (1e-16; sin(pi) is not 0): a
  // candidate whose density cell edge or score tie lies within that may go the other way,
  // rarely (4 of 1,230 here).
  EXPECT_GE(same, compared * 99 / 100) << same << " of " << compared << " the same";
}

TEST_F(MovingBaseTest, SolveAndSolveStreamTakeTheBasePerRequest) {
  const OccupancyGrid grid = BenchMap(2);
  const Pose2 target(9.0, 3.0, 0.4);
  grpc::ClientContext stream_context;
  stream_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  auto stream = stub_->SolveStream(&stream_context);
  for (int quarter_turns : {0, 1, 2, 3}) {
    const Pose2 motion(-4.0, 6.0, quarter_turns * std::numbers::pi / 2.0);
    const OccupancyGrid moved_grid = QuarterTurned(grid, quarter_turns, -4.0, 6.0);
    v1::SolveRequest at_origin, moved;
    *at_origin.mutable_grid() = WireGrid(grid);
    ToWire(target, at_origin.mutable_target());
    *moved.mutable_grid() = WireGrid(moved_grid);
    ToWire(motion * target, moved.mutable_target());
    ToWire(motion, moved.mutable_base());
    v1::SolveResponse a, b, c;
    ASSERT_TRUE(stub_->Solve(Context().get(), at_origin, &a).ok());
    ASSERT_TRUE(stub_->Solve(Context().get(), moved, &b).ok());
    ASSERT_TRUE(stream->Write(moved));
    ASSERT_TRUE(stream->Read(&c));
    EXPECT_EQ(States(a), States(b));
    EXPECT_EQ(States(b), States(c));
    ExpectAnswerFromBase(b, motion, motion * target, moved_grid);
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(MovingBaseTest, ANonFiniteBaseIsRefusedNamingTheField) {
  v1::SolveRequest request;
  ToWire(Pose2(5, 1, 0), request.mutable_target());
  request.mutable_base()->set_theta(std::nan(""));
  v1::SolveResponse r;
  const grpc::Status s = stub_->Solve(Context().get(), request, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("base.theta: must be finite"), std::string::npos)
      << s.error_message();
  v1::SolveBatchRequest batch;
  ToWire(Pose2(5, 1, 0), batch.add_targets());
  batch.mutable_base()->set_x(std::numeric_limits<double>::infinity());
  v1::SolveBatchResponse br;
  const grpc::Status bs = stub_->SolveBatch(Context().get(), batch, &br);
  EXPECT_EQ(bs.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bs.error_message().find("base.x"), std::string::npos) << bs.error_message();
}

}  // namespace
}  // namespace densik::test
