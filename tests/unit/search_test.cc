// The search modes and the reachability table, checked against brute-force enumeration of
// every configuration of short chains, with forward kinematics, errors and collisions computed
// by the independent reference geometry of test_geometry.h.
#include "densik/search.h"

#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <stop_token>
#include <thread>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "../common/sanitizers.h"
#include "densik/collision.h"
#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/reach.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::ReferenceGrid;

ReferenceGrid ReferenceOf(const OccupancyGrid& grid) {
  return {grid.origin(), grid.resolution(), grid.width(),
          grid.height(), grid.cells(),      grid.outside_occupied()};
}

// Error of eq. 15 computed without the library.
double ReferenceError(double x, double y, double theta, const Pose2& target, double l2) {
  const double dx = x - target.x(), dy = y - target.y();
  const double dt = test::WrapDifference(theta - target.theta());
  return std::sqrt(dx * dx + dy * dy + l2 * dt * dt);
}

// Every configuration of a revolute chain, with its end pose (unwrapped orientation) and,
// per map, whether any module body collides, all by the reference geometry.
struct Enumeration {
  struct Configuration {
    std::vector<int> states;
    test::Frame end;
    bool collides = false;
  };
  std::vector<Configuration> all;

  Enumeration(const std::vector<std::vector<test::Joint>>& module_states,
              const ReferenceGrid* grid) {
    const size_t p = module_states.size();
    std::vector<int> states(p, 0);
    while (true) {
      std::vector<test::Joint> joints;
      for (size_t i = 0; i < p; ++i)
        joints.push_back(module_states[i][static_cast<size_t>(states[i])]);
      const std::vector<test::Frame> frames = test::ChainFrames(joints);
      Configuration c{states, frames.back(), false};
      if (grid != nullptr) {
        Eigen::Vector2d from(0.0, 0.0);
        for (const test::Frame& f : frames) {
          const Eigen::Vector2d to(f.x, f.y);
          if (grid->SegmentCollides(from, to)) c.collides = true;
          from = to;
        }
      }
      all.push_back(std::move(c));
      size_t k = p;
      while (k > 0) {
        --k;
        if (++states[k] < static_cast<int>(module_states[k].size())) break;
        states[k] = 0;
        if (k == 0) return;
      }
    }
  }

  // Least error over every configuration (optionally over the collision-free ones only).
  double MinError(const Pose2& target, bool free_only,
                  double l2 = kDefaultLengthScaleSquared) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Configuration& c : all) {
      if (free_only && c.collides) continue;
      best = std::min(best, ReferenceError(c.end.x, c.end.y, c.end.theta, target, l2));
    }
    return best;
  }
};

std::vector<std::vector<test::Joint>> PaperJointTable(int modules) {
  std::vector<test::Joint> states;
  for (int s = 0; s < 5; ++s) states.push_back({test::PaperAngle(s), 1.0});
  return std::vector<std::vector<test::Joint>>(static_cast<size_t>(modules), states);
}

// A chain whose modules differ and whose angles are no whole fraction of a turn up to 64:
// the reachability table smears its orientation shifts over two bins.
Manipulator MixedManipulator(std::vector<std::vector<test::Joint>>* joints) {
  std::vector<Module> modules;
  joints->clear();
  const double steps[] = {25.0, 13.0, 25.0, 13.0, 25.0, 13.0};
  const double lengths[] = {0.7, 1.3, 0.7, 1.3, 0.7, 1.3};
  const int counts[] = {3, 4, 3, 4, 3, 4};
  for (int i = 0; i < 6; ++i) {
    modules.push_back(MakeRevoluteModule(counts[i], steps[i] * test::kDegree, lengths[i]));
    std::vector<test::Joint> js;
    const double middle = 0.5 * (counts[i] - 1);
    for (int s = 0; s < counts[i]; ++s)
      js.push_back({(s - middle) * steps[i] * test::kDegree, lengths[i]});
    joints->push_back(js);
  }
  return Manipulator("mixed-6", std::move(modules));
}

// A pose within `tolerance` (eq. 15) of (x, y, theta).
Pose2 Perturbed(std::mt19937_64& rng, const test::Frame& f, double tolerance, double l2) {
  std::normal_distribution<double> normal;
  double v[3] = {normal(rng), normal(rng), normal(rng)};
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double r = tolerance * 0.999 * std::cbrt(std::uniform_real_distribution<double>(0, 1)(rng));
  return Pose2(f.x + r * v[0] / norm, f.y + r * v[1] / norm,
               f.theta + r * v[2] / norm / std::sqrt(l2));
}

void ExpectConservative(const Manipulator& manipulator,
                        const std::vector<std::vector<test::Joint>>& joints,
                        const ReachTableOptions& options) {
  const ReachTable table = ReachTable::Build(manipulator, options);
  std::mt19937_64 rng(7);
  const int p = manipulator.num_modules();
  for (int first = 0; first < p; ++first) {
    const std::vector<std::vector<test::Joint>> suffix(joints.begin() + first, joints.end());
    const Enumeration e(suffix, nullptr);
    for (size_t k = 0; k < e.all.size(); k += 1 + e.all.size() / 1500) {
      const test::Frame& end = e.all[k].end;
      ASSERT_TRUE(table.MayReach(first, Pose2(end.x, end.y, end.theta))) << "section " << first;
      for (int n = 0; n < 4; ++n) {
        const Pose2 q = Perturbed(rng, end, options.tolerance, options.length_scale_squared);
        ASSERT_TRUE(table.MayReach(first, q))
            << "section " << first << " configuration " << k << " query " << q.x() << "," << q.y()
            << "," << q.theta();
      }
    }
  }
  // The empty section: the identity within tolerance only.
  EXPECT_TRUE(table.MayReach(p, Pose2(0.05, 0.0, 0.0)));
  EXPECT_FALSE(table.MayReach(p, Pose2(1.0, 0.0, 0.0)));
}

TEST(ReachTableTest, ConservativeForEnumeratedSectionsOfThePaperChain) {
  const Manipulator m = MakePaperManipulator(6);
  ExpectConservative(m, PaperJointTable(6), {});
}

TEST(ReachTableTest, ConservativeForComposedSections) {
  // Only the two tip modules are enumerated; four sections are composed.
  ReachTableOptions options;
  options.max_enumerated_configurations = 25;
  const Manipulator m = MakePaperManipulator(6);
  const ReachTable table = ReachTable::Build(m, options);
  EXPECT_EQ(table.first_enumerated(), 4);
  ExpectConservative(m, PaperJointTable(6), options);
}

TEST(ReachTableTest, ConservativeForMixedModulesWithSmearedOrientations) {
  std::vector<std::vector<test::Joint>> joints;
  const Manipulator m = MixedManipulator(&joints);
  ReachTableOptions options;
  options.max_enumerated_configurations = 40;  // compose most sections
  options.tolerance = 0.3;
  const ReachTable table = ReachTable::Build(m, options);
  EXPECT_EQ(table.theta_bins(), 64);
  ExpectConservative(m, joints, options);
}

TEST(ReachTableTest, EnumeratedSectionsAreTightWithinTwoCells) {
  // A pose the table marks has a configuration within tolerance + the cells' own extent:
  // two cell diagonals and two orientation bins.
  const Manipulator m = MakePaperManipulator(5);
  const ReachTableOptions options;
  const ReachTable table = ReachTable::Build(m, options);
  ASSERT_EQ(table.first_enumerated(), 0);
  const Enumeration e(PaperJointTable(5), nullptr);
  const double bin = 2.0 * test::kPi / table.theta_bins();
  const double slack = std::sqrt(8.0 * options.cell_size * options.cell_size +
                                 options.length_scale_squared * 4.0 * bin * bin);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> coord(-5.5, 5.5), angle(-test::kPi, test::kPi);
  int marked = 0, unmarked = 0;
  for (int n = 0; n < 3000; ++n) {
    const Pose2 q(coord(rng), coord(rng), angle(rng));
    const double best = e.MinError(q, false);
    if (table.MayReach(0, q)) {
      ++marked;
      EXPECT_LE(best, options.tolerance + slack) << q.x() << "," << q.y() << "," << q.theta();
    } else {
      ++unmarked;
      EXPECT_GT(best, options.tolerance) << q.x() << "," << q.y() << "," << q.theta();
    }
  }
  EXPECT_GT(marked, 0);
  EXPECT_GT(unmarked, 1000);  // most random poses are far from the sparse reachable set
  EXPECT_LT(table.MarkedFraction(0), 0.5);
}

TEST(ReachTableTest, RejectsInvalidOptions) {
  const Manipulator m = MakePaperManipulator(3);
  ReachTableOptions bad;
  bad.cell_size = 0.0;
  EXPECT_THROW(ReachTable::Build(m, bad), std::invalid_argument);
  bad = {};
  bad.tolerance = -1.0;
  EXPECT_THROW(ReachTable::Build(m, bad), std::invalid_argument);
  bad = {};
  bad.length_scale_squared = std::nan("");
  EXPECT_THROW(ReachTable::Build(m, bad), std::invalid_argument);
  bad = {};
  bad.max_enumerated_configurations = 0;
  EXPECT_THROW(ReachTable::Build(m, bad), std::invalid_argument);
}

TEST(ReachTableTest, CancelledBuildThrowsPromptlyWithoutATable) {
  const Manipulator m = MakePaperManipulator();
  // A stop requested before the build: no work at all.
  std::stop_source before;
  before.request_stop();
  EXPECT_THROW(ReachTable::Build(m, {}, before.get_token()), ReachTableCancelled);

  // A stop requested from another thread while the build runs (about 1 s in Release): the
  // build returns within a small share of that.
  using Clock = std::chrono::steady_clock;
  std::stop_source during;
  Clock::time_point requested;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    requested = Clock::now();
    during.request_stop();
  });
  bool cancelled = false;
  try {
    ReachTable::Build(m, {}, during.get_token());
  } catch (const ReachTableCancelled&) {
    cancelled = true;
  }
  const Clock::time_point returned = Clock::now();
  stopper.join();
  EXPECT_TRUE(cancelled);
  EXPECT_LT(std::chrono::duration<double>(returned - requested).count(),
            0.2 * densik::sanitizer::Slowdown(10.0));

  // A token that is never stopped builds the same table as none.
  std::stop_source unused;
  const ReachTable with = ReachTable::Build(MakePaperManipulator(6), {}, unused.get_token());
  const ReachTable without = ReachTable::Build(MakePaperManipulator(6));
  EXPECT_EQ(with.memory_bytes(), without.memory_bytes());
  for (int i = 0; i <= 6; ++i) EXPECT_EQ(with.MarkedFraction(i), without.MarkedFraction(i)) << i;
}

// A field of circles around the 7-module arm's workspace.
OccupancyGrid ShortArmObstacles(uint64_t seed) {
  CircleFieldSpec spec;
  spec.min_circles = 3;
  spec.max_circles = 5;
  spec.min_radius = 0.3;
  spec.max_radius = 0.8;
  spec.min_center = {1.0, -4.0};
  spec.max_center = {7.0, 4.0};
  return RasterizeCircles(RandomCircleField(seed, spec), {-1.0, -8.0}, 0.1, 100, 160);
}

// Targets: near the ends of random configurations (mostly reachable) and uniform in a box
// around the workspace (mostly not).
std::vector<Pose2> MixedTargets(const Enumeration& e, int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, e.all.size() - 1);
  std::uniform_real_distribution<double> x(-2.0, 8.0), y(-6.0, 6.0), angle(-test::kPi, test::kPi);
  std::vector<Pose2> targets;
  for (int n = 0; n < count; ++n) {
    if (n % 2 == 0) {
      targets.push_back(Perturbed(rng, e.all[pick(rng)].end, 0.3, kDefaultLengthScaleSquared));
    } else {
      targets.emplace_back(x(rng), y(rng), angle(rng));
    }
  }
  return targets;
}

// The returned solution, re-derived independently: FK, error, collisions.
void ExpectSolutionConsistent(const Manipulator& m, const SearchResult& r, const Pose2& target,
                              const ReferenceGrid* grid) {
  ASSERT_EQ(r.solution.states.size(), static_cast<size_t>(m.num_modules()));
  const std::vector<test::Frame> frames = test::ChainFrames(test::PaperJoints(r.solution.states));
  const double error = ReferenceError(frames.back().x, frames.back().y, frames.back().theta, target,
                                      kDefaultLengthScaleSquared);
  EXPECT_NEAR(r.solution.error, error, 1e-9);
  EXPECT_NEAR(r.solution.end_effector.x(), frames.back().x, 1e-9);
  EXPECT_NEAR(r.solution.end_effector.y(), frames.back().y, 1e-9);
  bool collides = false;
  if (grid != nullptr) {
    Eigen::Vector2d from(0.0, 0.0);
    for (const test::Frame& f : frames) {
      if (grid->SegmentCollides(from, Eigen::Vector2d(f.x, f.y))) collides = true;
      from = Eigen::Vector2d(f.x, f.y);
    }
  }
  EXPECT_EQ(r.solution.collision_free, !collides);
  EXPECT_EQ(r.solution.converged, !collides && error <= kDefaultTolerance);
  EXPECT_EQ(r.verdict == Verdict::kConverged, r.solution.converged);
}

struct ShortChain {
  Manipulator manipulator = MakePaperManipulator(7);
  SectionDensities densities = SectionDensities::Build(manipulator);
  ReachTable reach = ReachTable::Build(manipulator);
};

const ShortChain& Chain7() {
  static const ShortChain* chain = new ShortChain;
  return *chain;
}

// How the exact search meets the rest: the index holds the last 5 modules (the default), or
// the last 3 modules below a depth-first search pruned by composed tables, or there is no
// index and the search runs to the last module, or the index holds the whole chain. Above the
// index the search remembers exhausted frames, so these also check that memo; each layout runs
// alone and with a helper thread from the first expansion on (sharing the memo).
class ExactSearchTest : public testing::TestWithParam<std::tuple<int, bool>> {
 protected:
  int layout() const { return std::get<0>(GetParam()); }
  bool helped() const { return std::get<1>(GetParam()); }
};

ReachTableOptions TableOptions(int layout) {
  ReachTableOptions options;
  if (layout == 1) {
    options.max_indexed_configurations = 125;
    options.max_enumerated_configurations = 625;
  } else if (layout == 2) {
    options.max_indexed_configurations = 0;
  } else if (layout == 3) {
    options.max_indexed_configurations = 100'000;
  }
  return options;
}

INSTANTIATE_TEST_SUITE_P(TableLayouts, ExactSearchTest,
                         testing::Combine(testing::Values(0, 1, 2, 3), testing::Bool()));

// The first indexed module of each layout on the 7-module chain.
int IndexedFirst(int layout) {
  const int first[] = {2, 4, 7, 0};
  return first[layout];
}

TEST_P(ExactSearchTest, DecidesEveryTargetAsBruteForceDoes) {
  const ShortChain& c = Chain7();
  const ReachTable table = ReachTable::Build(c.manipulator, TableOptions(layout()));
  EXPECT_EQ(table.indexed_first(), IndexedFirst(layout()));
  const Searcher searcher(c.manipulator, c.densities, &table);
  SearchOptions exact = PresetOptions(SearchPreset::kExact);
  exact.helper_after = helped() ? std::chrono::nanoseconds(1) : std::chrono::nanoseconds(0);
  // Layout 1 also switches to the unordered phase early: what the ordered phase exhausted
  // stays remembered in the second. A helper joins in the unordered phase only: early too.
  if (layout() == 1) exact.ordered_nodes = 8;
  if (helped()) exact.ordered_nodes = 4;
  int joined = 0;
  int converged = 0, unreachable = 0, blocked = 0;
  for (uint64_t seed : {3u, 4u}) {
    const OccupancyGrid grid = ShortArmObstacles(seed);
    const ReferenceGrid reference = ReferenceOf(grid);
    const ObstacleField field(c.manipulator, grid);
    const Enumeration e(PaperJointTable(7), &reference);
    for (const Pose2& target : MixedTargets(e, 240, seed)) {
      const bool exists = e.MinError(target, true) <= kDefaultTolerance;
      const bool reachable = e.MinError(target, false) <= kDefaultTolerance;
      const SearchResult r = searcher.Search(target, &field, exact);
      ExpectSolutionConsistent(c.manipulator, r, target, &reference);
      joined += r.helped ? 1 : 0;
      if (exists) {
        EXPECT_EQ(r.verdict, Verdict::kConverged)
            << target.x() << "," << target.y() << "," << target.theta();
        ++converged;
      } else if (reachable) {
        EXPECT_EQ(r.verdict, Verdict::kBlocked);
        EXPECT_TRUE(r.exhausted);
        ++blocked;
      } else {
        EXPECT_EQ(r.verdict, Verdict::kUnreachable);
        EXPECT_TRUE(r.exhausted);
        ++unreachable;
      }
    }
  }
  // The targets exercise every verdict.
  EXPECT_GT(converged, 80);
  EXPECT_GT(unreachable, 80);
  EXPECT_GT(blocked, 0);
  // (Layout 3 has no tree: the index matches the whole chain at once.)
  if (helped() && SearchHelperLimit() > 0 && layout() != 3) {
    EXPECT_GT(joined, 20);
  } else if (!helped()) {
    EXPECT_EQ(joined, 0);
  }
}

// Modules that differ, at angles with no common step: frames met twice are rare, and what the
// search remembers must still never hide a configuration.
TEST(SearchTest, ExactModeDecidesAMixedChainWithObstaclesAsBruteForceDoes) {
  std::vector<std::vector<test::Joint>> joints;
  const Manipulator m = MixedManipulator(&joints);
  const SectionDensities densities = SectionDensities::Build(m);
  ReachTableOptions options;
  options.max_indexed_configurations = 12;  // the last two modules
  const ReachTable table = ReachTable::Build(m, options);
  const Searcher searcher(m, densities, &table);
  int converged = 0, blocked = 0;
  for (uint64_t seed : {11u, 12u}) {
    const OccupancyGrid grid = ShortArmObstacles(seed);
    const ReferenceGrid reference = ReferenceOf(grid);
    const ObstacleField field(m, grid);
    const Enumeration e(joints, &reference);
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<size_t> pick(0, e.all.size() - 1);
    for (int n = 0; n < 150; ++n) {
      const Pose2 target = Perturbed(rng, e.all[pick(rng)].end, 0.3, kDefaultLengthScaleSquared);
      const bool exists = e.MinError(target, true) <= kDefaultTolerance;
      const bool reachable = e.MinError(target, false) <= kDefaultTolerance;
      const SearchResult r = searcher.Search(target, &field, PresetOptions(SearchPreset::kExact));
      const Verdict expected = exists      ? Verdict::kConverged
                               : reachable ? Verdict::kBlocked
                                           : Verdict::kUnreachable;
      EXPECT_EQ(r.verdict, expected) << target.x() << "," << target.y() << "," << target.theta();
      converged += exists ? 1 : 0;
      blocked += reachable && !exists ? 1 : 0;
      if (r.verdict != Verdict::kConverged) continue;
      std::vector<test::Joint> chain;
      for (size_t i = 0; i < joints.size(); ++i)
        chain.push_back(joints[i][static_cast<size_t>(r.solution.states[i])]);
      const test::Frame end = test::ChainFrames(chain).back();
      EXPECT_LE(ReferenceError(end.x, end.y, end.theta, target, kDefaultLengthScaleSquared),
                kDefaultTolerance);
    }
  }
  EXPECT_GT(converged, 100);
  EXPECT_GT(blocked, 0) << "converged " << converged;
}

// A 7-module chain among obstacles, and exact with a helper from the start of its unordered
// phase (after 4 ordered expansions).
struct HelpedChain {
  static SearchOptions HelpedExact() {
    SearchOptions options = PresetOptions(SearchPreset::kExact);
    options.helper_after = std::chrono::nanoseconds(1);
    options.ordered_nodes = 4;
    return options;
  }
  const ShortChain& c = Chain7();
  const Searcher searcher{c.manipulator, c.densities, &c.reach};
  const OccupancyGrid grid = ShortArmObstacles(5);
  const ObstacleField field{c.manipulator, grid};
  const Enumeration e{PaperJointTable(7), nullptr};
  const SearchOptions helped = HelpedExact();
};

// The helper only proves sooner: what the search answers is the calling thread's, the same
// configuration as without it (it joins only the phase that runs to the end).
TEST(SearchTest, AHelperThreadChangesNoVerdictAndNoConvergedAnswer) {
  const HelpedChain h;
  SearchOptions alone = h.helped;
  alone.helper_after = std::chrono::nanoseconds(0);
  int converged = 0;
  for (const Pose2& target : MixedTargets(h.e, 200, 17)) {
    const SearchResult a = h.searcher.Search(target, &h.field, alone);
    const SearchResult r = h.searcher.Search(target, &h.field, h.helped);
    EXPECT_EQ(r.verdict, a.verdict);
    EXPECT_EQ(r.exhausted, a.exhausted);
    if (a.verdict == Verdict::kConverged) {
      EXPECT_EQ(r.solution.states, a.solution.states);
      ++converged;
    }
  }
  EXPECT_GT(converged, 50);
}

// The process-wide limit: 0 turns helpers off, and a search goes on alone when none is free.
TEST(SearchTest, TheHelperLimitBoundsTheHelpersThatJoin) {
  const HelpedChain h;
  const int default_limit = SearchHelperLimit();
  EXPECT_EQ(default_limit, static_cast<int>(std::max(1U, std::thread::hardware_concurrency())) - 1);
  EXPECT_THROW(SetSearchHelperLimit(-1), std::invalid_argument);
  int joined[2] = {0, 0};
  for (int limit : {0, 1}) {
    SetSearchHelperLimit(limit);
    for (const Pose2& target : MixedTargets(h.e, 40, 23)) {
      const SearchResult r = h.searcher.Search(target, &h.field, h.helped);
      // Only searches that expanded anything had the time to take a helper.
      if (r.nodes > 0) joined[limit] += r.helped ? 1 : 0;
      EXPECT_FALSE(r.helped && limit == 0);
    }
  }
  SetSearchHelperLimit(default_limit);
  EXPECT_EQ(joined[0], 0);
  EXPECT_GT(joined[1], 5);
}

TEST(SearchTest, ExactModeWithoutObstaclesOrTableMatchesBruteForce) {
  const ShortChain& c = Chain7();
  const Searcher with_table(c.manipulator, c.densities, &c.reach);
  const Searcher without_table(c.manipulator, c.densities, nullptr);
  const Enumeration e(PaperJointTable(7), nullptr);
  const SearchOptions exact = PresetOptions(SearchPreset::kExact);
  for (const Pose2& target : MixedTargets(e, 200, 9)) {
    const bool reachable = e.MinError(target, false) <= kDefaultTolerance;
    for (const Searcher* s : {&with_table, &without_table}) {
      const SearchResult r = s->Search(target, nullptr, exact);
      ExpectSolutionConsistent(c.manipulator, r, target, nullptr);
      EXPECT_EQ(r.verdict, reachable ? Verdict::kConverged : Verdict::kUnreachable);
    }
  }
}

TEST(SearchTest, BudgetedAndBeamModesNeverClaimWhatIsFalse) {
  const ShortChain& c = Chain7();
  const Searcher searcher(c.manipulator, c.densities, &c.reach);
  const OccupancyGrid grid = ShortArmObstacles(5);
  const ReferenceGrid reference = ReferenceOf(grid);
  const ObstacleField field(c.manipulator, grid);
  const Enumeration e(PaperJointTable(7), &reference);
  SearchOptions beam;
  beam.mode = SearchMode::kBeam;
  beam.beam_width = 4;
  SearchOptions budget;
  budget.mode = SearchMode::kDepthFirst;
  budget.node_budget = 5;
  const SearchOptions greedy = PresetOptions(SearchPreset::kFast);
  int beam_converged = 0, greedy_converged = 0;
  for (const Pose2& target : MixedTargets(e, 300, 21)) {
    const bool exists = e.MinError(target, true) <= kDefaultTolerance;
    const bool reachable = e.MinError(target, false) <= kDefaultTolerance;
    for (const SearchOptions* o : std::vector<const SearchOptions*>{&beam, &budget, &greedy}) {
      const SearchResult r = searcher.Search(target, &field, *o);
      ExpectSolutionConsistent(c.manipulator, r, target, &reference);
      if (r.verdict == Verdict::kConverged) {
        EXPECT_TRUE(exists);
      }
      if (r.verdict == Verdict::kUnreachable) {
        EXPECT_FALSE(reachable);
      }
      if (r.verdict == Verdict::kBlocked) {
        EXPECT_TRUE(reachable && !exists);
      }
      if (o == &beam) beam_converged += r.verdict == Verdict::kConverged;
      if (o == &greedy) greedy_converged += r.verdict == Verdict::kConverged;
      // Budgeted: the greedy pass, then at most node_budget expansions (twice when the
      // obstacle-free check follows an exhausted search).
      if (o == &budget) {
        EXPECT_LE(r.nodes, 2 * budget.node_budget);
      }
    }
  }
  EXPECT_GE(beam_converged, greedy_converged);
}

TEST(SearchTest, TimeBudgetIsHonouredOnAnEnclosedTarget) {
  // The target sits inside a closed ring of obstacles: reachable, but every configuration
  // collides. Without a table only the distance prunes, so the exhaustive proof is out of
  // reach of a millisecond; the search must stop when its budget runs out.
  const Manipulator m = MakePaperManipulator(17);
  const SectionDensities densities = SectionDensities::Build(m);
  const Searcher searcher(m, densities, nullptr);
  std::vector<uint8_t> cells(200 * 200, 0);
  for (int iy = 0; iy < 200; ++iy) {
    for (int ix = 0; ix < 200; ++ix) {
      const double x = -1.05 + 0.1 * (ix + 0.5), y = -10.05 + 0.1 * (iy + 0.5);
      const double r = std::hypot(x - 10.0, y);
      if (r > 2.0 && r < 2.5) cells[static_cast<size_t>(iy * 200 + ix)] = 1;
    }
  }
  // Offset by half a cell: a straight arm along y = 0 would otherwise pass between the cells
  // under the edge rule.
  const OccupancyGrid grid({-1.05, -10.05}, 0.1, 200, 200, cells);
  const ObstacleField field(m, grid);
  SearchOptions options = PresetOptions(SearchPreset::kExact);
  options.time_budget = std::chrono::milliseconds(5);
  const auto start = std::chrono::steady_clock::now();
  const SearchResult r = searcher.Search(Pose2(10.0, 0.0, 0.0), &field, options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.verdict, Verdict::kNotFound);
  EXPECT_FALSE(r.exhausted);
  EXPECT_GT(r.nodes, 0);
  EXPECT_LT(seconds, 1.0);  // generous: the budget is 5 ms
}

TEST(SearchTest, GreedyModeReportsAFarTargetUnreachable) {
  const ShortChain& c = Chain7();
  const Searcher searcher(c.manipulator, c.densities, &c.reach);
  const SearchResult far =
      searcher.Search(Pose2(7.5, 0.0, 0.0), nullptr, PresetOptions(SearchPreset::kFast));
  EXPECT_EQ(far.verdict, Verdict::kUnreachable);
  const SearchResult near =
      searcher.Search(Pose2(7.0, 0.0, 0.0), nullptr, PresetOptions(SearchPreset::kFast));
  EXPECT_EQ(near.verdict, Verdict::kConverged);
  EXPECT_NEAR(near.solution.error, 0.0, 1e-9);
}

TEST(SearchTest, RejectsInvalidOptionsAndForeignTables) {
  const ShortChain& c = Chain7();
  const Searcher searcher(c.manipulator, c.densities, &c.reach);
  SearchOptions bad;
  bad.beam_width = 0;
  EXPECT_THROW(searcher.Search(Pose2(1, 0, 0), nullptr, bad), std::invalid_argument);
  bad = {};
  bad.node_budget = -1;
  EXPECT_THROW(searcher.Search(Pose2(1, 0, 0), nullptr, bad), std::invalid_argument);
  bad = {};
  bad.helper_after = std::chrono::nanoseconds(-1);
  EXPECT_THROW(searcher.Search(Pose2(1, 0, 0), nullptr, bad), std::invalid_argument);
  bad = {};
  bad.solve.tolerance = -1.0;
  EXPECT_THROW(searcher.Search(Pose2(1, 0, 0), nullptr, bad), std::invalid_argument);
  const Manipulator other = MakePaperManipulator(6);
  const ReachTable other_table = ReachTable::Build(other);
  EXPECT_THROW(Searcher(c.manipulator, c.densities, &other_table), std::invalid_argument);
}

TEST(SearchTest, ConcurrentSearchesAgreeWithSequentialOnes) {
  const ShortChain& c = Chain7();
  const Searcher searcher(c.manipulator, c.densities, &c.reach);
  const OccupancyGrid grid = ShortArmObstacles(8);
  const ObstacleField field(c.manipulator, grid);
  const Enumeration e(PaperJointTable(7), nullptr);
  const std::vector<Pose2> targets = MixedTargets(e, 200, 31);
  // Without a helper thread, whose timing would change the fallback answers of blocked ones.
  SearchOptions exact = PresetOptions(SearchPreset::kExact);
  exact.helper_after = std::chrono::nanoseconds(0);
  std::vector<SearchResult> sequential;
  for (const Pose2& t : targets) sequential.push_back(searcher.Search(t, &field, exact));
  std::vector<std::vector<SearchResult>> parallel(2);
  std::vector<std::thread> threads;
  for (size_t k = 0; k < 2; ++k) {
    threads.emplace_back([&, k] {
      for (const Pose2& t : targets) parallel[k].push_back(searcher.Search(t, &field, exact));
    });
  }
  for (std::thread& t : threads) t.join();
  for (size_t k = 0; k < 2; ++k) {
    for (size_t i = 0; i < targets.size(); ++i) {
      EXPECT_EQ(parallel[k][i].solution.states, sequential[i].solution.states);
      EXPECT_EQ(parallel[k][i].verdict, sequential[i].verdict);
    }
  }
}

}  // namespace
}  // namespace densik
