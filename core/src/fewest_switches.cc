#include "densik/fewest_switches.h"

#include "found_solution.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace densik {

int CountSwitches(std::span<const int> from, std::span<const int> to) {
  if (from.size() != to.size()) {
    throw std::invalid_argument("switches: configurations of different lengths");
  }
  int switches = 0;
  for (size_t i = 0; i < from.size(); ++i) switches += from[i] != to[i];
  return switches;
}

namespace {

using Clock = std::chrono::steady_clock;

// Levels searched exhaustively before the ordinary search: a target that moved a little is
// usually met within two switches, and these levels cost microseconds to a few hundred.
constexpr int kCheapLevels = 3;
// With a budget (or a mode that is not exhaustive) the levels after the ordinary search stop
// here, each within the options' node budget.
constexpr int kBudgetedLevels = 4;

void ValidateCurrent(const Manipulator& manipulator, std::span<const int> current) {
  if (static_cast<int>(current.size()) != manipulator.num_modules()) {
    throw std::invalid_argument("current_states: " + std::to_string(current.size()) +
                                " states for " + std::to_string(manipulator.num_modules()) +
                                " modules");
  }
  for (int i = 0; i < manipulator.num_modules(); ++i) {
    const int state = current[static_cast<size_t>(i)];
    if (state < 0 || state >= static_cast<int>(manipulator.module(i).states.size())) {
      throw std::invalid_argument("current_states[" + std::to_string(i) + "]: state " +
                                  std::to_string(state) + " out of range");
    }
  }
}

// What the ordinary search would refuse, refused before the levels run.
void ValidateQuery(const Manipulator& arm, const Pose2& target, const ObstacleField* obstacles,
                   const SolveOptions& options) {
  const Pose2 base = options.base.value_or(arm.base());
  if (!std::isfinite(target.x()) || !std::isfinite(target.y()) || !std::isfinite(target.theta()) ||
      !std::isfinite(base.x()) || !std::isfinite(base.y()) || !std::isfinite(base.theta())) {
    throw std::invalid_argument("switch search: the target and the base must be finite");
  }
  if (!(options.tolerance >= 0.0) || !(options.length_scale_squared >= 0.0)) {
    throw std::invalid_argument("switch search: tolerance and L^2 must be >= 0");
  }
  if (obstacles != nullptr && obstacles->num_modules() != arm.num_modules()) {
    throw std::invalid_argument("switch search: obstacle field prepared for another arm");
  }
}

// One level-by-level search for one query.
class SwitchLevels {
 public:
  SwitchLevels(const Searcher& searcher, const Pose2& target, const ObstacleField* obstacles,
               const SearchOptions& options, std::span<const int> current,
               const ConfigurationFilter& accept)
      : arm_(searcher.solver().manipulator()),
        accept_(accept),
        reach_(searcher.reach()),
        target_(target),
        obstacles_(obstacles),
        current_(current.begin(), current.end()),
        base_(options.solve.base.value_or(arm_.base())),
        p_(arm_.num_modules()),
        tol_(options.solve.tolerance),
        l2_(options.solve.length_scale_squared),
        table_usable_(reach_ != nullptr && tol_ <= reach_->tolerance() &&
                      l2_ >= reach_->length_scale_squared()),
        deadline_(options.time_budget.count() > 0 ? Clock::now() + options.time_budget
                                                  : Clock::time_point::max()) {
    // The rest of the chain as it is: tail_[i] composes modules i..P-1 in their present states.
    tail_.assign(static_cast<size_t>(p_ + 1), Pose2());
    suffix_reach_.assign(static_cast<size_t>(p_ + 1), 0.0);
    for (int i = p_ - 1; i >= 0; --i) {
      tail_[static_cast<size_t>(i)] =
          Transform(i, current_[static_cast<size_t>(i)]) * tail_[static_cast<size_t>(i + 1)];
      suffix_reach_[static_cast<size_t>(i)] =
          suffix_reach_[static_cast<size_t>(i + 1)] + arm_.module(i).Reach();
    }
    states_ = current_;
  }

  // Searches every configuration with at most `level` switches (none with fewer exists) within
  // `node_budget` expansions (0 = none). true when it found one (best_states()).
  bool Level(int level, int64_t node_budget) {
    node_limit_ = node_budget > 0 ? nodes_ + node_budget : std::numeric_limits<int64_t>::max();
    cut_ = false;
    best_error_ = std::numeric_limits<double>::infinity();
    best_states_.clear();
    states_ = current_;
    if (MayReach(0, base_)) Descend(0, base_, level);
    return !best_states_.empty();
  }

  // The last Level covered everything it did not prune.
  bool exhausted() const { return !cut_; }
  int64_t nodes() const { return nodes_; }
  const std::vector<int>& best_states() const { return best_states_; }

 private:
  const Pose2& Transform(int module, int state) const {
    return arm_.module(module).states[static_cast<size_t>(state)].transform;
  }

  bool MayReach(int first, const Pose2& proximal) const {
    const Pose2 relative = proximal.Between(target_);
    if (table_usable_) return reach_->MayReach(first, relative);
    const double bound = suffix_reach_[static_cast<size_t>(first)] + tol_;
    return relative.x() * relative.x() + relative.y() * relative.y() <= bound * bound;
  }

  bool Collides(int module, int state, const Pose2& proximal) const {
    return obstacles_ != nullptr && obstacles_->BodyCollides(module, state, proximal);
  }

  bool OutOfBudget() {
    if (nodes_ >= node_limit_) return true;
    if ((nodes_ & 255) == 0 && deadline_ != Clock::time_point::max() && Clock::now() > deadline_) {
      node_limit_ = nodes_;
      return true;
    }
    return false;
  }

  // Modules `first`..P-1 in their present states from `proximal`: a candidate when its end
  // lies within tolerance and none of those bodies collides.
  void TryPresentTail(int first, const Pose2& proximal) {
    const double error = PoseError(proximal * tail_[static_cast<size_t>(first)], target_, l2_);
    if (error > tol_ || error >= best_error_) return;
    Pose2 frame = proximal;
    for (int i = first; i < p_; ++i) {
      const int state = current_[static_cast<size_t>(i)];
      if (Collides(i, state, frame)) return;
      frame = frame * Transform(i, state);
    }
    candidate_ = states_;
    std::copy(current_.begin() + first, current_.end(), candidate_.begin() + first);
    if (accept_ && !accept_(candidate_)) return;
    best_error_ = error;
    best_states_ = candidate_;
  }

  // Module `i` onwards from its proximal frame, with at most `switches` changes left.
  void Descend(int i, const Pose2& proximal, int switches) {
    if (switches == 0 || i == p_) {
      TryPresentTail(i, proximal);
      return;
    }
    if (OutOfBudget()) {
      cut_ = true;
      return;
    }
    ++nodes_;
    const int present = current_[static_cast<size_t>(i)];
    const int num_states = static_cast<int>(arm_.module(i).states.size());
    // The present state first: the chains that keep it spend no switch here.
    for (int k = -1; k < num_states; ++k) {
      const int state = k < 0 ? present : k;
      if (k == present) continue;
      const Pose2 distal = proximal * Transform(i, state);
      if (!MayReach(i + 1, distal) || Collides(i, state, proximal)) continue;
      states_[static_cast<size_t>(i)] = state;
      Descend(i + 1, distal, switches - (state != present));
    }
    states_[static_cast<size_t>(i)] = present;
  }

  const Manipulator& arm_;
  const ConfigurationFilter& accept_;
  const ReachTable* reach_;
  const Pose2 target_;
  const ObstacleField* obstacles_;
  const std::vector<int> current_;
  const Pose2 base_;
  const int p_;
  const double tol_;
  const double l2_;
  const bool table_usable_;
  const Clock::time_point deadline_;
  std::vector<Pose2> tail_;
  std::vector<double> suffix_reach_;
  std::vector<int> states_;
  std::vector<int> best_states_;
  std::vector<int> candidate_;
  double best_error_ = 0.0;
  int64_t nodes_ = 0;
  int64_t node_limit_ = 0;
  bool cut_ = false;
};

// Whether the levels run without a node budget, so that each is exhaustive unless the time
// budget cuts it (which the level reports).
bool ExhaustiveLevels(const SearchOptions& options) {
  return options.mode == SearchMode::kDepthFirst && options.node_budget == 0;
}

}  // namespace

SwitchSearchResult SearchFewestSwitches(const Searcher& searcher, const Pose2& target,
                                        const ObstacleField* obstacles,
                                        const SearchOptions& options, std::span<const int> current,
                                        const ConfigurationFilter& accept) {
  const auto start = Clock::now();
  const Manipulator& arm = searcher.solver().manipulator();
  ValidateQuery(arm, target, obstacles, options.solve);
  ValidateCurrent(arm, current);
  const bool exact = ExhaustiveLevels(options);
  SwitchLevels levels(searcher, target, obstacles, options, current, accept);
  SwitchSearchResult result;
  auto finish = [&](int level, bool lower_levels_exhausted) {
    result.search.solution =
        internal::FoundSolution(arm, levels.best_states(), target, options.solve);
    result.search.verdict = Verdict::kConverged;
    result.switches = level;
    result.minimal = lower_levels_exhausted;
    result.search.nodes += levels.nodes();
    result.search.solution.solve_time = Clock::now() - start;
    return result;
  };

  // The cheap levels first; they are exhaustive unless the time budget runs out.
  bool all_exhausted = true;
  for (int level = 0; level < kCheapLevels && level <= arm.num_modules(); ++level) {
    const bool found = levels.Level(level, 0);
    if (found) return finish(level, all_exhausted);
    all_exhausted = all_exhausted && levels.exhausted();
  }

  // The ordinary search: the verdict, and an upper bound on the switches. It gets what is left
  // of the time budget, so that the whole query keeps to it.
  SearchOptions ordinary_options = options;
  if (options.time_budget.count() > 0) {
    const auto left = options.time_budget - (Clock::now() - start);
    ordinary_options.time_budget = std::max(left, std::chrono::nanoseconds(1));
  }
  result.search = searcher.Search(target, obstacles, ordinary_options);
  const Solution& ordinary = result.search.solution;
  if (!ordinary.converged) {
    result.switches = CountSwitches(current, ordinary.states);
    result.search.nodes += levels.nodes();
    result.search.solution.solve_time = Clock::now() - start;
    return result;
  }
  // An answer the filter refuses bounds nothing: the levels go on to the whole chain.
  const bool bounded = !accept || accept(ordinary.states);
  const int bound = bounded ? CountSwitches(current, ordinary.states) : arm.num_modules();
  // The exact preset also searches the bound's own level, for the solution of least error.
  const int last_level = exact ? bound : std::min(bound - 1, kBudgetedLevels);
  for (int level = kCheapLevels; level <= last_level; ++level) {
    const bool found = levels.Level(level, exact ? 0 : options.node_budget);
    if (found) return finish(level, all_exhausted);
    all_exhausted = all_exhausted && levels.exhausted();
  }
  result.switches = CountSwitches(current, ordinary.states);
  result.minimal = bounded && exact && all_exhausted;
  result.accepted = bounded;
  result.search.nodes += levels.nodes();
  result.search.solution.solve_time = Clock::now() - start;
  return result;
}

}  // namespace densik
