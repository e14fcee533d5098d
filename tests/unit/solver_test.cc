#include "densik/solver.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/sectors.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::ReferenceGrid;

constexpr int kModules = 17;

ReferenceGrid ReferenceOf(const OccupancyGrid& grid) {
  return {grid.origin(), grid.resolution(), grid.width(),
          grid.height(), grid.cells(),      grid.outside_occupied()};
}

// A deterministic subset of the benchmark's 20 x 14 x 30 target grid:
// every 29th of the 8,400 poses, which visits every orientation index.
std::vector<Pose2> GridTargets() {
  std::vector<Pose2> targets;
  for (int n = 0; n < 8400; n += 29) {
    const int i = n / (14 * 30), j = (n / 30) % 14, k = n % 30;
    targets.emplace_back(18.0 * i / 19.0, 12.0 * j / 13.0, -test::kPi + 2 * test::kPi * k / 30);
  }
  return targets;
}

const char* Name(Avoidance a) {
  switch (a) {
    case Avoidance::kNone:
      return "NONE";
    case Avoidance::kA:
      return "A";
    case Avoidance::kAB:
      return "AB";
    case Avoidance::kABC:
      return "ABC";
  }
  return "?";
}

// The default manipulator and its section densities, built once per test program run.
class PaperSolverTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    manipulator_ = std::make_unique<Manipulator>(MakePaperManipulator(kModules));
    densities_ = std::make_unique<SectionDensities>(SectionDensities::Build(*manipulator_));
  }
  static void TearDownTestSuite() {
    densities_.reset();
    manipulator_.reset();
  }
  static const Manipulator& manipulator() { return *manipulator_; }
  static const SectionDensities& densities() { return *densities_; }
  static Solver MakeSolver() { return Solver(manipulator(), densities()); }

  // Checks a solution against independent computations (and, for the greedy choices, against
  // the documented rule evaluated with the already tested density lookups and sector counts).
  static void CheckSolution(const Solution& solution, const Pose2& target,
                            const ObstacleField* field, const SolveOptions& options) {
    ASSERT_EQ(solution.states.size(), static_cast<size_t>(kModules));
    for (int s : solution.states) ASSERT_TRUE(s >= 0 && s < 5) << s;
    ASSERT_EQ(solution.frames.size(), static_cast<size_t>(kModules));

    // Forward kinematics by angle accumulation.
    const std::vector<test::Frame> fk = test::ChainFrames(test::PaperJoints(solution.states));
    for (int i = 0; i < kModules; ++i) {
      const Pose2& f = solution.frames[static_cast<size_t>(i)];
      ASSERT_NEAR(f.x(), fk[static_cast<size_t>(i)].x, 1e-9) << "frame " << i;
      ASSERT_NEAR(f.y(), fk[static_cast<size_t>(i)].y, 1e-9) << "frame " << i;
      ASSERT_NEAR(test::WrapDifference(f.theta() - fk[static_cast<size_t>(i)].theta), 0.0, 1e-9);
    }
    const test::Frame& end = fk.back();
    ASSERT_NEAR(solution.end_effector.x(), end.x, 1e-9);
    ASSERT_NEAR(solution.end_effector.y(), end.y, 1e-9);
    ASSERT_NEAR(test::WrapDifference(solution.end_effector.theta() - end.theta), 0.0, 1e-9);

    // Eq. 15.
    auto error_of = [&](const test::Frame& f) {
      const double dx = target.x() - f.x, dy = target.y() - f.y;
      const double dt = test::WrapDifference(target.theta() - f.theta);
      return std::sqrt(dx * dx + dy * dy + 0.1 * dt * dt);
    };
    ASSERT_NEAR(solution.error, error_of(end), 1e-9);

    // Exact collision verdict over all bodies.
    const ReferenceGrid reference = field != nullptr ? ReferenceOf(field->grid()) : ReferenceGrid{};
    const int first_colliding =
        field != nullptr ? reference.FirstCollidingBody({0.0, 0.0}, fk) : -1;
    ASSERT_EQ(solution.collision_free, first_colliding < 0);
    ASSERT_EQ(solution.first_colliding_module, first_colliding);
    ASSERT_EQ(solution.converged, solution.collision_free && solution.error <= options.tolerance);

    // The last module: least error among the states whose body is free (any state if none is).
    const test::Frame before = fk[kModules - 2];
    double best_free = std::numeric_limits<double>::infinity();
    double best_any = std::numeric_limits<double>::infinity();
    for (int s = 0; s < 5; ++s) {
      const test::Frame tip{before.x + std::cos(before.theta + test::PaperAngle(s)),
                            before.y + std::sin(before.theta + test::PaperAngle(s)),
                            before.theta + test::PaperAngle(s)};
      const double e = error_of(tip);
      best_any = std::min(best_any, e);
      const bool free =
          field == nullptr || !reference.SegmentCollides({before.x, before.y}, {tip.x, tip.y});
      if (free) best_free = std::min(best_free, e);
    }
    const double expected_last = std::isfinite(best_free) ? best_free : best_any;
    ASSERT_NEAR(solution.error, expected_last, 1e-9) << "last module did not take the best state";

    // Modules before the last: the chosen state is the best by (K_o * rho, then lower k_o, then
    // distal end nearer the target, then lower index).
    const Avoidance avoidance = field != nullptr ? options.avoidance : Avoidance::kNone;
    Pose2 proximal = manipulator().base();
    for (int i = 0; i + 1 < kModules; ++i) {
      const DensityFunction& rest = densities().AfterModule(i);
      int best = -1;
      double best_score = 0, best_strength = 0, best_distance = 0;
      for (int s = 0; s < 5; ++s) {
        const Pose2 candidate =
            proximal * manipulator().module(i).states[static_cast<size_t>(s)].transform;
        const double rho = rest.Lookup(candidate.Between(target));
        const double strength = avoidance == Avoidance::kNone
                                    ? 0.0
                                    : ObstacleStrength(field->Count(i, s, proximal, avoidance),
                                                       options.weights, avoidance);
        const double score = ObstacleFactor(strength) * rho;
        const double dx = target.x() - candidate.x(), dy = target.y() - candidate.y();
        const double distance = dx * dx + dy * dy;
        const bool better = best < 0 || score > best_score ||
                            (score == best_score &&
                             (strength < best_strength ||
                              (strength == best_strength && distance < best_distance - 1e-9)));
        if (better) {
          best = s;
          best_score = score;
          best_strength = strength;
          best_distance = distance;
        }
      }
      ASSERT_EQ(solution.states[static_cast<size_t>(i)], best) << "module " << i;
      proximal = solution.frames[static_cast<size_t>(i)];
    }
  }

 private:
  static std::unique_ptr<Manipulator> manipulator_;
  static std::unique_ptr<SectionDensities> densities_;
};
std::unique_ptr<Manipulator> PaperSolverTest::manipulator_;
std::unique_ptr<SectionDensities> PaperSolverTest::densities_;

TEST_F(PaperSolverTest, SolutionsSatisfyTheirInvariantsForEveryVariant) {
  const Solver solver = MakeSolver();
  const std::vector<Pose2> targets = GridTargets();
  ASSERT_GE(targets.size(), 280u);
  struct Map {
    std::string name;
    OccupancyGrid grid;
  };
  std::vector<Map> maps;
  maps.push_back(
      {"random circles 42", RasterizeCircles(RandomCircleField(42), {-1.0, -6.0}, 0.1, 200, 190)});
  maps.push_back({"map_1000", io::LoadMapServerMap(std::filesystem::path(DENSIK_TEST_DATA_DIR) /
                                                   "bench" / "map_1000.yaml")});
  for (const Map& map : maps) {
    const ObstacleField field(manipulator(), map.grid);
    for (Avoidance avoidance : {Avoidance::kNone, Avoidance::kA, Avoidance::kAB, Avoidance::kABC}) {
      SCOPED_TRACE(map.name + " " + Name(avoidance));
      SolveOptions options;
      options.avoidance = avoidance;
      int converged = 0, free = 0, used = 0;
      for (const Pose2& target : targets) {
        if (map.grid.OccupiedAt(target.translation())) continue;  // as the benchmark does
        ++used;
        const Solution solution = solver.Solve(target, &field, options);
        CheckSolution(solution, target, &field, options);
        if (HasFatalFailure()) return;
        converged += solution.converged;
        free += solution.collision_free;
      }
      std::cout << map.name << " " << Name(avoidance) << ": " << used << " targets, converged "
                << 100.0 * converged / used << "%, collision-free " << 100.0 * free / used << "%\n";
      EXPECT_GT(converged, 0);
    }
  }
  // Free space, with avoidance requested: no obstacle, every solution collision-free.
  SolveOptions options;
  options.tolerance = 0.3;
  for (const Pose2& target : targets) {
    const Solution solution = solver.Solve(target, nullptr, options);
    CheckSolution(solution, target, nullptr, options);
    if (HasFatalFailure()) return;
    ASSERT_TRUE(solution.collision_free);
  }
}

TEST_F(PaperSolverTest, ObstacleFreeConvergenceOnReachableTargets) {
  const Solver solver = MakeSolver();
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> state(0, 4);
  const double tolerances[] = {0.1, 0.2, 0.3, 0.5};
  int converged[4] = {0, 0, 0, 0};
  constexpr int kTargets = 500;
  SolveOptions options;
  options.avoidance = Avoidance::kNone;
  for (int trial = 0; trial < kTargets; ++trial) {
    std::vector<int> states(kModules);
    for (int& s : states) s = state(rng);
    const test::Frame end = test::ChainFrames(test::PaperJoints(states)).back();
    const Pose2 target(end.x, end.y, end.theta);
    const Solution solution = solver.Solve(target, nullptr, options);
    CheckSolution(solution, target, nullptr, options);
    if (HasFatalFailure()) return;
    for (int t = 0; t < 4; ++t) converged[t] += solution.error <= tolerances[t];
  }
  for (int t = 0; t < 4; ++t) {
    std::cout << "obstacle-free, reachable targets: converged at " << tolerances[t] << ": "
              << 100.0 * converged[t] / kTargets << "%\n";
    RecordProperty("converged_at_" + std::to_string(tolerances[t]).substr(0, 3), converged[t]);
  }
  // Measured 94% at 0.2 (470 of 500; 73% at 0.1, 99.6% at 0.3) with this seed. The bound
  // leaves room for changes of the discretization that do not break the method.
  EXPECT_GE(converged[1], 0.8 * kTargets);
  EXPECT_GE(converged[3], converged[1]);
}

TEST_F(PaperSolverTest, ExactlyReachableUniqueTargets) {
  const Solver solver = MakeSolver();
  // Only the straight arm reaches (17, 0, 0): every section density is zero elsewhere.
  const Solution straight = solver.Solve(Pose2(17.0, 0.0, 0.0));
  EXPECT_EQ(straight.states, std::vector<int>(kModules, 2));
  EXPECT_NEAR(straight.error, 0.0, 1e-9);
  EXPECT_TRUE(straight.converged);
  // Far outside the reach: a deterministic best effort, never converged.
  const Solution far = solver.Solve(Pose2(100.0, 0.0, 0.0));
  CheckSolution(far, Pose2(100.0, 0.0, 0.0), nullptr, SolveOptions{});
  EXPECT_FALSE(far.converged);
  EXPECT_GE(far.error, 100.0 - 17.0 - 1e-9);
  EXPECT_EQ(far.states, solver.Solve(Pose2(100.0, 0.0, 0.0)).states);
}

TEST_F(PaperSolverTest, SameInputGivesTheSameAnswer) {
  const Solver solver = MakeSolver();
  const Solver twin = MakeSolver();
  const ObstacleField field(manipulator(),
                            RasterizeCircles(RandomCircleField(5), {-1.0, -6.0}, 0.1, 200, 190));
  const std::vector<Pose2> targets = GridTargets();
  for (Avoidance avoidance : {Avoidance::kNone, Avoidance::kABC}) {
    SolveOptions options;
    options.avoidance = avoidance;
    for (size_t k = 0; k < targets.size(); k += 3) {
      const Solution a = solver.Solve(targets[k], &field, options);
      const Solution b = solver.Solve(targets[k], &field, options);
      const Solution c = twin.Solve(targets[k], &field, options);
      ASSERT_EQ(a.states, b.states);
      ASSERT_EQ(a.states, c.states);
      ASSERT_EQ(a.error, b.error);
      ASSERT_EQ(a.collision_free, c.collision_free);
    }
  }
}

TEST_F(PaperSolverTest, ConcurrentSolvesMatchSequentialOnes) {
  const Solver solver = MakeSolver();
  const ObstacleField field(manipulator(),
                            RasterizeCircles(RandomCircleField(9), {-1.0, -6.0}, 0.1, 200, 190));
  std::vector<Pose2> targets;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> x(0.0, 18.0), y(0.0, 12.0), t(-test::kPi, test::kPi);
  for (int k = 0; k < 200; ++k) targets.emplace_back(x(rng), y(rng), t(rng));
  SolveOptions options;  // ABC
  std::vector<Solution> sequential;
  for (const Pose2& target : targets) sequential.push_back(solver.Solve(target, &field, options));

  std::vector<Solution> results[2];
  auto work = [&](int id) {
    // The two threads walk the targets in opposite orders so that they overlap on every one.
    results[id].resize(targets.size());
    for (size_t k = 0; k < targets.size(); ++k) {
      const size_t index = id == 0 ? k : targets.size() - 1 - k;
      results[id][index] = solver.Solve(targets[index], &field, options);
    }
  };
  std::thread first(work, 0);
  std::thread second(work, 1);
  first.join();
  second.join();
  for (int id = 0; id < 2; ++id) {
    for (size_t k = 0; k < targets.size(); ++k) {
      ASSERT_EQ(results[id][k].states, sequential[k].states) << "thread " << id << " target " << k;
      ASSERT_EQ(results[id][k].error, sequential[k].error);
      ASSERT_EQ(results[id][k].collision_free, sequential[k].collision_free);
      ASSERT_EQ(results[id][k].converged, sequential[k].converged);
    }
  }
}

TEST_F(PaperSolverTest, RejectsInvalidInput) {
  const Solver solver = MakeSolver();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(solver.Solve(Pose2(nan, 0.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(solver.Solve(Pose2(0.0, inf, 0.0)), std::invalid_argument);
  EXPECT_THROW(solver.Solve(Pose2(0.0, -inf, 0.0)), std::invalid_argument);
  EXPECT_THROW(solver.Solve(Pose2(1.0, 1.0, nan)), std::invalid_argument);
  EXPECT_THROW(solver.Solve(Pose2(1.0, 1.0, inf)), std::invalid_argument);
  SolveOptions negative;
  negative.tolerance = -0.1;
  EXPECT_THROW(solver.Solve(Pose2(5.0, 1.0, 0.0), nullptr, negative), std::invalid_argument);
  SolveOptions not_a_number;
  not_a_number.tolerance = nan;
  EXPECT_THROW(solver.Solve(Pose2(5.0, 1.0, 0.0), nullptr, not_a_number), std::invalid_argument);
  // An obstacle field prepared for a manipulator with another number of modules.
  const Manipulator short_arm = MakePaperManipulator(10);
  const ObstacleField other(short_arm, OccupancyGrid());
  EXPECT_THROW(solver.Solve(Pose2(5.0, 1.0, 0.0), &other), std::invalid_argument);
  // Tolerance zero is allowed.
  SolveOptions exact;
  exact.tolerance = 0.0;
  EXPECT_NO_THROW(solver.Solve(Pose2(5.0, 1.0, 0.0), nullptr, exact));
}

TEST(SolverConstructionTest, RejectsDensitiesOfAnotherManipulator) {
  const Manipulator six = MakePaperManipulator(6);
  const Manipulator five = MakePaperManipulator(5);
  const SectionDensities densities = SectionDensities::Build(five);
  EXPECT_THROW(Solver(six, densities), std::invalid_argument);
  EXPECT_THROW(Solver(MakePaperManipulator(17), SectionDensities()), std::invalid_argument);
  EXPECT_NO_THROW(Solver(five, densities));
  // A small manipulator solves exactly reachable targets exactly.
  const Solver solver(five, densities);
  const Solution straight = solver.Solve(Pose2(5.0, 0.0, 0.0));
  EXPECT_EQ(straight.states, std::vector<int>(5, 2));
  EXPECT_TRUE(straight.converged);
}

TEST(SolverConstructionTest, MixedChainsUseEachModulesOwnStates) {
  // Equal modules share their transforms inside the solver; modules of another kind in between
  // must keep theirs. Checked against forward kinematics and the edge rule computed here.
  struct Kind {
    int states;
    double step;
    double length;
  };
  const Kind five{5, 18.0 * test::kDegree, 1.0}, three{3, 30.0 * test::kDegree, 0.6};
  const std::vector<Kind> kinds = {five, five, three, five, five, three, five};
  std::vector<Module> modules;
  for (const Kind& k : kinds) modules.push_back(MakeRevoluteModule(k.states, k.step, k.length));
  const Manipulator mixed("mixed-7", modules);
  const SectionDensities densities = SectionDensities::Build(mixed);
  const Solver solver(mixed, densities);
  const std::vector<Circle> circles = {{{3.0, 2.5}, 0.6}, {{4.5, -1.5}, 0.5}};
  const OccupancyGrid grid = RasterizeCircles(circles, {-1.0, -6.0}, 0.1, 90, 120);
  const ObstacleField field(mixed, grid);
  const test::ReferenceGrid reference{grid.origin(), grid.resolution(), grid.width(),
                                      grid.height(), grid.cells(),      grid.outside_occupied()};
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> x(1.0, 5.5), y(-3.0, 3.0), theta(-test::kPi, test::kPi);
  int collision_free = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Pose2 target(x(rng), y(rng), theta(rng));
    SolveOptions options;
    options.avoidance = trial % 2 == 0 ? Avoidance::kABC : Avoidance::kNone;
    const Solution solution = solver.Solve(target, &field, options);
    ASSERT_EQ(solution.states.size(), kinds.size());
    std::vector<test::Joint> joints;
    for (size_t i = 0; i < kinds.size(); ++i) {
      const int s = solution.states[i];
      ASSERT_GE(s, 0);
      ASSERT_LT(s, kinds[i].states);
      joints.push_back({(s - (kinds[i].states - 1) / 2.0) * kinds[i].step, kinds[i].length});
    }
    const std::vector<test::Frame> frames = test::ChainFrames(joints);
    for (size_t i = 0; i < frames.size(); ++i) {
      EXPECT_NEAR(solution.frames[i].x(), frames[i].x, 1e-9)
          << "trial " << trial << " module " << i;
      EXPECT_NEAR(solution.frames[i].y(), frames[i].y, 1e-9)
          << "trial " << trial << " module " << i;
      EXPECT_NEAR(test::WrapDifference(solution.frames[i].theta() - frames[i].theta), 0.0, 1e-9);
    }
    const int first = reference.FirstCollidingBody(Eigen::Vector2d::Zero(), frames);
    EXPECT_EQ(solution.first_colliding_module, first) << "trial " << trial;
    collision_free += first < 0;
  }
  // Both verdicts occur, so the comparison above means something.
  EXPECT_GT(collision_free, 20);
  EXPECT_LT(collision_free, 200);
}

TEST(SolverConstructionTest, RejectsDensitiesOfAManipulatorWithTheSameModuleCount) {
  // The densities carry a fingerprint of the modules, not just their number.
  const Manipulator paper = MakePaperManipulator(5);
  const Manipulator other("other-5", std::vector<Module>(5, MakeRevoluteModule(3, 0.5236, 0.5)));
  const SectionDensities densities = SectionDensities::Build(paper);
  EXPECT_THROW(Solver(other, densities), std::invalid_argument);
}

}  // namespace
}  // namespace densik
