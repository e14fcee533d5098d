// The fewest-switches objective against brute force: every configuration of a 7-module paper
// arm (78,125), its end pose and collisions by the reference geometry, the fewest switches from
// the present configuration among those collision-free within tolerance, the least error among
// those.
#include "densik/fewest_switches.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/reach.h"
#include "densik/sectors.h"
#include "test_geometry.h"

namespace densik {
namespace {

constexpr int kModules = 7;

double ReferenceError(const test::Frame& end, const Pose2& target) {
  const double dx = end.x - target.x(), dy = end.y - target.y();
  const double dt = test::WrapDifference(end.theta - target.theta());
  return std::sqrt(dx * dx + dy * dy + kDefaultLengthScaleSquared * dt * dt);
}

// Blocks of occupied cells across the arm's workspace.
test::ReferenceGrid Blocks() {
  test::ReferenceGrid grid;
  grid.origin = Eigen::Vector2d(-2.0, -6.0);
  grid.resolution = 0.25;
  grid.width = 40;
  grid.height = 48;
  grid.cells.assign(static_cast<size_t>(grid.width * grid.height), 0);
  for (auto [x0, y0] : {std::pair{22, 30}, {30, 14}, {14, 6}, {34, 34}}) {
    for (int y = y0; y < y0 + 3; ++y) {
      for (int x = x0; x < x0 + 3; ++x) grid.cells[static_cast<size_t>(y * grid.width + x)] = 1;
    }
  }
  return grid;
}

struct Configuration {
  std::vector<int> states;
  test::Frame end;
  bool collides = false;
};

// Every configuration, by the reference geometry.
std::vector<Configuration> Enumerate(const test::ReferenceGrid& grid) {
  std::vector<Configuration> all;
  std::vector<int> states(kModules, 0);
  while (true) {
    const std::vector<test::Frame> frames = test::ChainFrames(test::PaperJoints(states));
    Configuration c{states, frames.back(), false};
    Eigen::Vector2d from(0.0, 0.0);
    for (const test::Frame& f : frames) {
      c.collides = c.collides || grid.SegmentCollides(from, Eigen::Vector2d(f.x, f.y));
      from = Eigen::Vector2d(f.x, f.y);
    }
    all.push_back(std::move(c));
    int k = kModules - 1;
    while (k >= 0 && ++states[static_cast<size_t>(k)] == 5) states[static_cast<size_t>(k--)] = 0;
    if (k < 0) return all;
  }
}

int Hamming(const std::vector<int>& a, const std::vector<int>& b) {
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

struct Fixture {
  Manipulator arm = MakePaperManipulator(kModules);
  SectionDensities densities = SectionDensities::Build(arm);
  ReachTable reach = ReachTable::Build(arm);
  test::ReferenceGrid reference = Blocks();
  OccupancyGrid grid{reference.origin, reference.resolution, reference.width,
                     reference.height, reference.cells,      false};
  ObstacleField field{arm, grid};
  std::vector<Configuration> all = Enumerate(reference);
};

const Fixture& Shared() {
  static const Fixture* fixture = new Fixture;
  return *fixture;
}

// The present configuration: a random one, or (half of the time) the one nearest the target
// with a few modules changed, as a controller's last answer would be.
std::vector<int> Present(std::mt19937_64& rng, const Configuration& near) {
  std::vector<int> states = near.states;
  std::uniform_int_distribution<int> module(0, kModules - 1), state(0, 4), changes(0, 4);
  if (rng() % 2 == 0) {
    for (int& s : states) s = state(rng);
  } else {
    for (int c = changes(rng); c > 0; --c) states[static_cast<size_t>(module(rng))] = state(rng);
  }
  return states;
}

TEST(FewestSwitchesTest, TheExactPresetProvesTheBruteForceMinimum) {
  const Fixture& f = Shared();
  const Searcher searcher(f.arm, f.densities, &f.reach);
  const SearchOptions exact = PresetOptions(SearchPreset::kExact);
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<size_t> pick(0, f.all.size() - 1);
  std::normal_distribution<double> jitter(0.0, 0.08);
  int found = 0, none = 0, zero = 0, several = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const Configuration& near = f.all[pick(rng)];
    const Pose2 target(near.end.x + jitter(rng), near.end.y + jitter(rng),
                       near.end.theta + jitter(rng));
    const std::vector<int> present = Present(rng, near);
    // Brute force: the fewest switches, then the least error among those.
    int fewest = std::numeric_limits<int>::max();
    double least = std::numeric_limits<double>::infinity();
    for (const Configuration& c : f.all) {
      const double error = ReferenceError(c.end, target);
      if (c.collides || error > kDefaultTolerance) continue;
      const int switches = Hamming(c.states, present);
      if (switches < fewest || (switches == fewest && error < least)) {
        fewest = switches;
        least = error;
      }
    }
    const SwitchSearchResult r = SearchFewestSwitches(searcher, target, &f.field, exact, present);
    SCOPED_TRACE(trial);
    if (fewest == std::numeric_limits<int>::max()) {
      ++none;
      EXPECT_FALSE(r.search.solution.converged);
      EXPECT_TRUE(r.search.verdict == Verdict::kBlocked ||
                  r.search.verdict == Verdict::kUnreachable);
      continue;
    }
    ++found;
    zero += fewest == 0;
    several += fewest >= 2;
    ASSERT_TRUE(r.search.solution.converged);
    EXPECT_EQ(r.search.verdict, Verdict::kConverged);
    EXPECT_TRUE(r.minimal);
    EXPECT_EQ(r.switches, fewest);
    EXPECT_EQ(Hamming(r.search.solution.states, present), fewest);
    // The answer itself, by the reference geometry.
    const std::vector<test::Frame> frames =
        test::ChainFrames(test::PaperJoints(r.search.solution.states));
    EXPECT_NEAR(ReferenceError(frames.back(), target), least, 1e-9);
    EXPECT_NEAR(r.search.solution.error, least, 1e-9);
    Eigen::Vector2d from(0.0, 0.0);
    for (const test::Frame& fr : frames) {
      EXPECT_FALSE(f.reference.SegmentCollides(from, Eigen::Vector2d(fr.x, fr.y)));
      from = Eigen::Vector2d(fr.x, fr.y);
    }
  }
  EXPECT_GT(found, 60);
  EXPECT_GT(none, 0);
  EXPECT_GT(zero, 0);
  EXPECT_GT(several, 20);
}

// A filter (here: module 2 may not end in the present state of module 3, and the tip only in
// state 2) changes what counts: the exact preset proves the brute-force minimum among the
// configurations the filter accepts.
TEST(FewestSwitchesTest, TheExactPresetProvesTheMinimumAmongFilteredConfigurations) {
  const Fixture& f = Shared();
  const Searcher searcher(f.arm, f.densities, &f.reach);
  const SearchOptions exact = PresetOptions(SearchPreset::kExact);
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<size_t> pick(0, f.all.size() - 1);
  std::normal_distribution<double> jitter(0.0, 0.08);
  int found = 0, refused_only = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Configuration& near = f.all[pick(rng)];
    const Pose2 target(near.end.x + jitter(rng), near.end.y + jitter(rng),
                       near.end.theta + jitter(rng));
    const std::vector<int> present = Present(rng, near);
    auto accepted = [&](std::span<const int> s) { return s[2] != present[3] && s[6] == 2; };
    int fewest = std::numeric_limits<int>::max();
    bool any = false;
    for (const Configuration& c : f.all) {
      if (c.collides || ReferenceError(c.end, target) > kDefaultTolerance) continue;
      any = true;
      if (accepted(c.states)) fewest = std::min(fewest, Hamming(c.states, present));
    }
    const SwitchSearchResult r =
        SearchFewestSwitches(searcher, target, &f.field, exact, present, accepted);
    SCOPED_TRACE(trial);
    if (fewest == std::numeric_limits<int>::max()) {
      refused_only += any;
      // Nothing acceptable: the ordinary answer (if any), marked as refused.
      if (r.search.solution.converged) {
        EXPECT_FALSE(r.accepted);
      }
      EXPECT_FALSE(r.minimal);
      continue;
    }
    ++found;
    ASSERT_TRUE(r.search.solution.converged);
    EXPECT_TRUE(r.accepted);
    EXPECT_TRUE(r.minimal);
    EXPECT_TRUE(accepted(r.search.solution.states));
    EXPECT_EQ(r.switches, fewest);
    EXPECT_EQ(Hamming(r.search.solution.states, present), fewest);
  }
  EXPECT_GT(found, 25);
  EXPECT_GT(refused_only, 0);
}

TEST(FewestSwitchesTest, BudgetedPresetsReturnAValidAnswerAndCountItsSwitches) {
  const Fixture& f = Shared();
  const Searcher searcher(f.arm, f.densities, &f.reach);
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<size_t> pick(0, f.all.size() - 1);
  for (SearchPreset preset : {SearchPreset::kFast, SearchPreset::kBalanced}) {
    int minimal = 0;
    for (int trial = 0; trial < 60; ++trial) {
      const Configuration& near = f.all[pick(rng)];
      const Pose2 target(near.end.x + 0.03, near.end.y - 0.02, near.end.theta + 0.01);
      const std::vector<int> present = Present(rng, near);
      const SwitchSearchResult r =
          SearchFewestSwitches(searcher, target, &f.field, PresetOptions(preset), present);
      EXPECT_EQ(r.switches, Hamming(r.search.solution.states, present));
      if (!r.search.solution.converged) continue;
      const std::vector<test::Frame> frames =
          test::ChainFrames(test::PaperJoints(r.search.solution.states));
      EXPECT_LE(ReferenceError(frames.back(), target), kDefaultTolerance);
      // A proved minimum must be one: no configuration with fewer switches converges.
      if (!r.minimal) continue;
      ++minimal;
      for (const Configuration& c : f.all) {
        if (!c.collides && ReferenceError(c.end, target) <= kDefaultTolerance) {
          EXPECT_GE(Hamming(c.states, present), r.switches);
        }
      }
    }
    EXPECT_GT(minimal, 0);
  }
}

TEST(FewestSwitchesTest, APresentConfigurationOfTheWrongShapeIsRefused) {
  const Fixture& f = Shared();
  const Searcher searcher(f.arm, f.densities, &f.reach);
  const SearchOptions options = PresetOptions(SearchPreset::kBalanced);
  const Pose2 target(5.0, 1.0, 0.2);
  EXPECT_THROW(SearchFewestSwitches(searcher, target, nullptr, options, std::vector<int>(6, 0)),
               std::invalid_argument);
  EXPECT_THROW(SearchFewestSwitches(searcher, target, nullptr, options,
                                    std::vector<int>{0, 1, 2, 3, 4, 5, 0}),
               std::invalid_argument);
  EXPECT_THROW(SearchFewestSwitches(searcher, target, nullptr, options,
                                    std::vector<int>{0, 1, 2, -1, 4, 0, 0}),
               std::invalid_argument);
  EXPECT_THROW(SearchFewestSwitches(searcher, Pose2(std::nan(""), 0, 0), nullptr, options,
                                    std::vector<int>(7, 2)),
               std::invalid_argument);
}

TEST(FewestSwitchesTest, CountSwitchesCountsDifferingModules) {
  EXPECT_EQ(CountSwitches(std::vector<int>{0, 1, 2}, std::vector<int>{0, 1, 2}), 0);
  EXPECT_EQ(CountSwitches(std::vector<int>{0, 1, 2}, std::vector<int>{4, 1, 3}), 2);
  EXPECT_THROW(CountSwitches(std::vector<int>{0}, std::vector<int>{0, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace densik
