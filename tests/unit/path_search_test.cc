// SolvePath's core: one configuration per waypoint, checked by reference geometry (forward
// kinematics, error, collisions, switches recounted) and against following the path one
// waypoint at a time with the fewest-switches search, which it must never do worse than.
#include "densik/path_search.h"

#include <cmath>
#include <cstdio>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "densik/collision.h"
#include "densik/fewest_switches.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/reach.h"
#include "densik/section_densities.h"
#include "test_geometry.h"

namespace densik {
namespace {

constexpr int kModules = 7;

struct Fixture {
  Manipulator arm = MakePaperManipulator(kModules);
  SectionDensities densities = SectionDensities::Build(arm);
  ReachTable reach = ReachTable::Build(arm);
  std::vector<Circle> circles{{{3.0, 3.5}, 0.6}, {{5.5, -1.5}, 0.5}, {{1.0, -4.0}, 0.7}};
  OccupancyGrid grid = RasterizeCircles(circles, Eigen::Vector2d(-8.0, -8.0), 0.1, 160, 160);
  ObstacleField field{arm, grid};
  Searcher searcher{arm, densities, &reach};
};

const Fixture& Shared() {
  static const Fixture* fixture = new Fixture;
  return *fixture;
}

// An arc around the base, the target turning with it.
std::vector<Pose2> Arc(double radius, double from, double to, int waypoints) {
  std::vector<Pose2> path;
  for (int k = 0; k < waypoints; ++k) {
    const double a = from + (to - from) * k / (waypoints - 1);
    path.emplace_back(radius * std::cos(a), radius * std::sin(a), a + 1.2);
  }
  return path;
}

bool ReferenceCollides(const OccupancyGrid& grid, std::span<const int> states) {
  Eigen::Vector2d from(0.0, 0.0);
  for (const test::Frame& f : test::ChainFrames(test::PaperJoints(states))) {
    const Eigen::Vector2d to(f.x, f.y);
    // The circles' cells by the grid itself; the segment test is collision.h's exact one.
    if (SegmentCollides(grid, from, to)) return true;
    from = to;
  }
  return false;
}

// Following the path: each waypoint's fewest switches from the arm's configuration.
int GreedyTotal(const Fixture& f, const std::vector<Pose2>& path, std::vector<int> arm,
                const SearchOptions& options, int* converged) {
  int total = 0;
  *converged = 0;
  for (const Pose2& target : path) {
    const SwitchSearchResult r = SearchFewestSwitches(f.searcher, target, &f.field, options, arm);
    if (!r.search.solution.converged) continue;
    ++*converged;
    total += CountSwitches(arm, r.search.solution.states);
    arm = r.search.solution.states;
  }
  return total;
}

void ExpectValidPath(const Fixture& f, const std::vector<Pose2>& path,
                     const std::vector<int>& start, const PathResult& r) {
  ASSERT_TRUE(r.complete);
  ASSERT_EQ(r.waypoints.size(), path.size());
  std::vector<int> arm = start;
  int converged = 0, total = 0;
  for (size_t k = 0; k < path.size(); ++k) {
    const PathWaypoint& w = r.waypoints[k];
    EXPECT_EQ(w.previous, arm) << "waypoint " << k;
    const std::vector<int>& states = w.search.solution.states;
    ASSERT_EQ(states.size(), size_t{kModules});
    const test::Frame end = test::ChainFrames(test::PaperJoints(states)).back();
    const double dx = end.x - path[k].x(), dy = end.y - path[k].y();
    const double dt = test::WrapDifference(end.theta - path[k].theta());
    const double error = std::sqrt(dx * dx + dy * dy + 0.1 * dt * dt);
    EXPECT_NEAR(w.search.solution.error, error, 1e-9);
    const bool converged_here = error <= 0.2 && !ReferenceCollides(f.grid, states);
    EXPECT_EQ(w.search.solution.converged, converged_here) << "waypoint " << k;
    const bool safe = !w.transition || w.transition->status == TransitionStatus::kSafe;
    EXPECT_EQ(w.moved, converged_here && safe) << "waypoint " << k;
    if (!w.moved) continue;
    ++converged;
    total += CountSwitches(arm, states);
    arm = states;
  }
  EXPECT_EQ(r.converged, converged);
  EXPECT_EQ(r.total_switches, total);
}

TEST(PathSearchTest, NeverSwitchesMoreThanFollowingThePath) {
  const Fixture& f = Shared();
  const std::vector<int> start(kModules, 2);
  int better = 0;
  for (auto [radius, from, to] : {std::tuple{4.5, -1.0, 1.5}, {5.5, 0.5, 2.5}, {6.0, -0.5, 1.0}}) {
    const std::vector<Pose2> path = Arc(radius, from, to, 30);
    PathOptions options;
    options.search = PresetOptions(SearchPreset::kBalanced);
    const PathResult r = SearchPath(f.searcher, path, &f.field, start, options);
    ExpectValidPath(f, path, start, r);
    int greedy_converged = 0;
    const int greedy = GreedyTotal(f, path, start, options.search, &greedy_converged);
    EXPECT_EQ(r.converged, greedy_converged);
    EXPECT_LE(r.total_switches, greedy);
    better += r.total_switches < greedy;
    std::printf("arc r=%.1f: %d converged, %d switches (following: %d)\n", radius, r.converged,
                r.total_switches, greedy);
  }
  EXPECT_GT(better, 0);  // looking ahead pays somewhere
}

TEST(PathSearchTest, OneCandidateIsFollowingThePath) {
  const Fixture& f = Shared();
  const std::vector<int> start(kModules, 2);
  const std::vector<Pose2> path = Arc(4.5, -1.0, 1.5, 20);
  PathOptions options;
  options.search = PresetOptions(SearchPreset::kBalanced);
  options.candidates = 1;
  const PathResult r = SearchPath(f.searcher, path, &f.field, start, options);
  ExpectValidPath(f, path, start, r);
  int converged = 0;
  EXPECT_EQ(r.total_switches, GreedyTotal(f, path, start, options.search, &converged));
}

TEST(PathSearchTest, PlannedStepsHaveSafeTransitions) {
  const Fixture& f = Shared();
  const std::vector<int> start(kModules, 2);
  const std::vector<Pose2> path = Arc(4.5, -1.0, 1.5, 20);
  PathOptions options;
  options.search = PresetOptions(SearchPreset::kBalanced);
  options.plan_transitions = true;
  const PathResult r = SearchPath(f.searcher, path, &f.field, start, options);
  ExpectValidPath(f, path, start, r);
  for (const PathWaypoint& w : r.waypoints) {
    if (!w.moved) continue;
    ASSERT_TRUE(w.transition.has_value());
    EXPECT_EQ(w.transition->status, TransitionStatus::kSafe);
    std::vector<int> config = w.previous;
    for (const Switch& s : w.transition->switches) {
      EXPECT_FALSE(SwitchMotionCollides(f.grid, f.arm, config, s.module, s.to_state, Pose2()));
      config[static_cast<size_t>(s.module)] = s.to_state;
      EXPECT_FALSE(ReferenceCollides(f.grid, config));
    }
    EXPECT_EQ(config, w.search.solution.states);
  }
}

TEST(PathSearchTest, AnUnreachableWaypointLeavesTheArmWhereItIs) {
  const Fixture& f = Shared();
  const std::vector<int> start(kModules, 2);
  std::vector<Pose2> path = Arc(4.5, 0.0, 0.5, 5);
  path.insert(path.begin() + 2, Pose2(30.0, 0.0, 0.0));
  PathOptions options;
  options.search = PresetOptions(SearchPreset::kExact);
  const PathResult r = SearchPath(f.searcher, path, &f.field, start, options);
  ExpectValidPath(f, path, start, r);
  EXPECT_FALSE(r.waypoints[2].search.solution.converged);
  EXPECT_EQ(r.waypoints[2].search.verdict, Verdict::kUnreachable);
  EXPECT_EQ(r.waypoints[3].previous, r.waypoints[1].search.solution.states);
}

TEST(PathSearchTest, ThePassedDeadlineStopsThePath) {
  const Fixture& f = Shared();
  PathOptions options;
  options.deadline = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  const PathResult r = SearchPath(f.searcher, Arc(4.5, 0.0, 1.0, 10), &f.field,
                                  std::vector<int>(kModules, 2), options);
  EXPECT_FALSE(r.complete);
  EXPECT_TRUE(r.waypoints.empty());
}

TEST(PathSearchTest, BadArgumentsAreRefused) {
  const Fixture& f = Shared();
  PathOptions options;
  const std::vector<Pose2> path = Arc(4.5, 0.0, 1.0, 3);
  EXPECT_THROW(SearchPath(f.searcher, path, &f.field, std::vector<int>(3, 2), options),
               std::invalid_argument);
  options.candidates = 0;
  EXPECT_THROW(SearchPath(f.searcher, path, &f.field, std::vector<int>(kModules, 2), options),
               std::invalid_argument);
}

}  // namespace
}  // namespace densik
