#include "densik/search.h"

#include "found_solution.h"
#include "frame_memo.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

namespace densik {

std::string_view VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConverged:
      return "converged";
    case Verdict::kNotFound:
      return "not_found";
    case Verdict::kUnreachable:
      return "unreachable";
    case Verdict::kBlocked:
      return "blocked";
  }
  return "unknown";
}

std::string_view SearchModeName(SearchMode mode) {
  switch (mode) {
    case SearchMode::kGreedy:
      return "greedy";
    case SearchMode::kDepthFirst:
      return "depth_first";
    case SearchMode::kBeam:
      return "beam";
  }
  return "unknown";
}

std::string_view PresetName(SearchPreset preset) {
  switch (preset) {
    case SearchPreset::kFast:
      return "fast";
    case SearchPreset::kBalanced:
      return "balanced";
    case SearchPreset::kExact:
      return "exact";
  }
  return "unknown";
}

SearchOptions PresetOptions(SearchPreset preset) {
  SearchOptions options;
  switch (preset) {
    case SearchPreset::kFast:
      options.mode = SearchMode::kGreedy;
      break;
    case SearchPreset::kBalanced:
      options.mode = SearchMode::kDepthFirst;
      options.node_budget = 64;
      break;
    case SearchPreset::kExact:
      options.mode = SearchMode::kDepthFirst;
      options.ordered_nodes = 1024;
      options.helper_after = std::chrono::milliseconds(2);
      break;
  }
  return options;
}

namespace {

using Clock = std::chrono::steady_clock;

// A candidate state of one module below a partial chain.
struct Child {
  double score;  // the paper's score K_o * rho of the rest at the target: higher first
  int state;
  Pose2 distal;  // world distal frame of the module in this state
};

// Higher score first; equal scores keep the lower state index first (stable).
void SortChildren(Child* children, int count) {
  for (int k = 1; k < count; ++k) {
    const Child c = children[k];
    int j = k;
    for (; j > 0 && children[j - 1].score < c.score; --j) children[j] = children[j - 1];
    children[j] = c;
  }
}

// @throws std::invalid_argument as Searcher::Search documents.
void ValidateSearchOptions(const SearchOptions& options) {
  if (options.beam_width < 1) throw std::invalid_argument("search: beam_width must be >= 1");
  if (options.node_budget < 0) throw std::invalid_argument("search: node_budget must be >= 0");
  if (options.time_budget.count() < 0) {
    throw std::invalid_argument("search: time_budget must be >= 0");
  }
  if (options.helper_after.count() < 0) {
    throw std::invalid_argument("search: helper_after must be >= 0");
  }
}

// Helper threads running in the process, and the most that may: by default one per hardware
// thread but one, so that the rare long search takes an idle core.
std::atomic<int> running_helpers{0};
std::atomic<int> helper_limit{static_cast<int>(std::max(1U, std::thread::hardware_concurrency())) -
                              1};

}  // namespace

void SetSearchHelperLimit(int most) {
  if (most < 0) throw std::invalid_argument("search: the helper limit must be >= 0");
  helper_limit.store(most, std::memory_order_relaxed);
}

int SearchHelperLimit() { return helper_limit.load(std::memory_order_relaxed); }

// One search: the target, the options and the scratch space of the calling thread.
class Searcher::Run {
 public:
  Run(const Searcher& searcher, const Pose2& target, const ObstacleField* obstacles,
      const SearchOptions& options)
      : s_(searcher),
        target_(target),
        obstacles_(obstacles),
        options_(options),
        base_(options.solve.base.value_or(searcher.manipulator_.base())),
        p_(searcher.manipulator_.num_modules()),
        tol_(options.solve.tolerance),
        l2_(options.solve.length_scale_squared),
        avoidance_(obstacles != nullptr ? options.solve.avoidance : Avoidance::kNone),
        table_usable_(searcher.reach_ != nullptr && tol_ <= searcher.reach_->tolerance() &&
                      l2_ >= searcher.reach_->length_scale_squared()),
        match_depth_(searcher.reach_ != nullptr ? searcher.reach_->indexed_first()
                                                : searcher.manipulator_.num_modules()),
        deadline_(options.time_budget.count() > 0 ? Clock::now() + options.time_budget
                                                  : Clock::time_point::max()),
        helper_start_(options.helper_after.count() > 0 ? Clock::now() + options.helper_after
                                                       : Clock::time_point::max()) {}
  ~Run();

  // Whether the modules `first`..P-1 may end within tolerance of the target from `proximal`.
  bool MayReach(int first, const Pose2& proximal) const {
    const Pose2 relative = proximal.Between(target_);
    if (table_usable_) return s_.reach_->MayReach(first, relative);
    const double bound = s_.suffix_reach_[static_cast<size_t>(first)] + tol_;
    return relative.x() * relative.x() + relative.y() * relative.y() <= bound * bound;
  }

  // Depth-first search with backtracking. true when a converged solution was found (in
  // states_); `exhausted_` tells whether the search ended by covering everything (itself, or
  // its helper from the other end).
  bool DepthFirst(const ObstacleField* obstacles, int64_t node_budget, bool ordered) {
    interrupted_ = timed_out_;
    proved_by_helper_ = false;
    // Only a search that runs to the end takes a helper: under a budget counted in expansions
    // the nodes the helper exhausted would let it reach further, and answer otherwise. The
    // obstacle-free check after a proof is short.
    helper_allowed_ = node_budget == 0 && obstacles != nullptr;
    if (helper_allowed_ && helper_of_ == nullptr && Clock::now() >= helper_start_) {
      StartHelper(obstacles);
    }
    const bool found = SearchTree(obstacles, node_budget, ordered);
    helper_.reset();  // stops and joins it
    if (proved_by_helper_) exhausted_ = true;
    return found;
  }

  bool SearchTree(const ObstacleField* obstacles, int64_t node_budget, bool ordered) {
    ordered_ = ordered;
    exhausted_ = false;
    const Pose2 base = base_;
    if (!MayReach(0, base)) {
      exhausted_ = true;
      return false;
    }
    const size_t width = s_.max_states_;
    children_.resize(static_cast<size_t>(p_) * width);
    counts_.assign(static_cast<size_t>(p_), 0);
    next_.assign(static_cast<size_t>(p_), 0);
    states_.assign(static_cast<size_t>(p_), 0);
    proximal_.resize(static_cast<size_t>(p_));
    const int64_t start_nodes = nodes_;
    UseMemoFor(obstacles);

    if (match_depth_ == 0 || p_ == 1) {
      proximal_[0] = base;
      const bool found = match_depth_ == 0 ? Match(0, obstacles) : Leaf(obstacles);
      exhausted_ = !found;
      return found;
    }
    Expand(0, base, obstacles);
    int depth = 0;
    while (depth >= 0) {
      const size_t d = static_cast<size_t>(depth);
      if (next_[d] == counts_[d]) {
        memo_->Insert(depth, proximal_[d]);
        --depth;
        continue;
      }
      if (node_budget > 0 && nodes_ - start_nodes >= node_budget) return false;
      if ((nodes_ & 63) == 0 && Interrupted(obstacles)) return false;
      const Child& child = children_[d * width + static_cast<size_t>(next_[d]++)];
      ++nodes_;
      states_[d] = child.state;
      if (depth + 1 == match_depth_) {
        proximal_[d + 1] = child.distal;
        if (Match(depth + 1, obstacles)) return true;
        if (interrupted_) return false;
        memo_->Insert(depth + 1, child.distal);
        continue;
      }
      if (IsLeaf(depth + 1)) {
        proximal_[d + 1] = child.distal;
        if (Leaf(obstacles)) return true;
        continue;
      }
      Expand(depth + 1, child.distal, obstacles);
      ++depth;
    }
    exhausted_ = true;
    return false;
  }

  // The memo holds facts about one obstacle field: a search on another starts it afresh.
  void UseMemoFor(const ObstacleField* obstacles) {
    if (memo_field_ == obstacles) return;
    memo_->Clear();
    memo_field_ = obstacles;
  }

  // Polled every few expansions: the time budget, the helper's proof and the helper's start;
  // a helper polls only its stop. true (interrupted_): the search must return.
  bool Interrupted(const ObstacleField* obstacles);
  void StartHelper(const ObstacleField* obstacles);

  // Module `depth` is searched by Leaf (the last one, when the index does not match it).
  bool IsLeaf(int depth) const { return depth != match_depth_ && depth == p_ - 1; }

  // An exhaustive search in two phases: ordered by score for the first ordered_nodes
  // expansions, then (when neither found nor proved) over again in state order.
  bool PhasedDepthFirst(const ObstacleField* obstacles) {
    const int64_t start_nodes = nodes_;
    const int64_t budget = options_.node_budget;
    const int64_t ordered_nodes = options_.ordered_nodes;
    const bool phased = ordered_nodes > 0 && (budget == 0 || ordered_nodes < budget);
    if (DepthFirst(obstacles, phased ? ordered_nodes : budget, /*ordered=*/true)) return true;
    if (!phased || exhausted_ || timed_out_) return false;
    const int64_t left = budget == 0 ? 0 : budget - (nodes_ - start_nodes);
    if (budget > 0 && left <= 0) return false;
    return DepthFirst(obstacles, left, /*ordered=*/false);
  }

  // Beam search: true when a converged solution was found (in states_).
  bool Beam(int width) {
    const size_t w = static_cast<size_t>(width);
    const size_t p = static_cast<size_t>(p_);
    const Pose2 base = base_;
    if (!MayReach(0, base)) {
      exhausted_ = true;
      return false;
    }
    // A partial chain: its states (p ints in chain_states_), its last distal frame.
    struct Chain {
      Pose2 frame;
      double score;
      int parent;
      int state;
    };
    std::vector<Chain> beam{{base, 0.0, -1, -1}};
    std::vector<int> beam_states;  // row k: the states of beam[k]
    beam_states.assign(p, 0);
    std::vector<Chain> candidates;
    std::vector<int> next_states;
    for (int i = 0; i + 1 < p_; ++i) {
      if (Clock::now() >= deadline_) {
        timed_out_ = true;
        return false;
      }
      candidates.clear();
      const Module& module = s_.manipulator_.module(i);
      for (size_t b = 0; b < beam.size(); ++b) {
        ++nodes_;
        for (size_t st = 0; st < module.states.size(); ++st) {
          const Pose2 distal = beam[b].frame * module.states[st].transform;
          if (!MayReach(i + 1, distal)) continue;
          const int state = static_cast<int>(st);
          if (obstacles_ != nullptr && obstacles_->BodyCollides(i, state, beam[b].frame)) continue;
          candidates.push_back({distal, Score(i, state, beam[b].frame, distal, obstacles_),
                                static_cast<int>(b), state});
        }
      }
      if (candidates.empty()) return false;  // no proof: the beam dropped other chains
      const size_t keep = std::min(w, candidates.size());
      std::partial_sort(candidates.begin(), candidates.begin() + static_cast<long>(keep),
                        candidates.end(), [](const Chain& a, const Chain& b) {
                          if (a.score != b.score) return a.score > b.score;
                          if (a.parent != b.parent) return a.parent < b.parent;
                          return a.state < b.state;
                        });
      candidates.resize(keep);
      next_states.assign(keep * p, 0);
      for (size_t k = 0; k < keep; ++k) {
        const size_t parent = static_cast<size_t>(candidates[k].parent);
        std::copy_n(&beam_states[parent * p], i, &next_states[k * p]);
        next_states[k * p + static_cast<size_t>(i)] = candidates[k].state;
      }
      beam.swap(candidates);
      beam_states.swap(next_states);
    }
    // The last module: the least error within tolerance among the collision-free ends.
    const Module& last = s_.manipulator_.module(p_ - 1);
    double best_error = std::numeric_limits<double>::infinity();
    for (size_t b = 0; b < beam.size(); ++b) {
      for (size_t st = 0; st < last.states.size(); ++st) {
        const double error = PoseError(beam[b].frame * last.states[st].transform, target_, l2_);
        if (error > tol_ || error >= best_error) continue;
        if (obstacles_ != nullptr &&
            obstacles_->BodyCollides(p_ - 1, static_cast<int>(st), beam[b].frame)) {
          continue;
        }
        best_error = error;
        states_.assign(&beam_states[b * p], &beam_states[b * p] + p);
        states_.back() = static_cast<int>(st);
      }
    }
    return best_error <= tol_;
  }

  const std::vector<int>& states() const { return states_; }
  const std::vector<int>& fallback_states() const { return fallback_states_; }
  bool has_fallback() const { return !fallback_states_.empty(); }
  double fallback_error() const { return fallback_error_; }
  void SetFallback(const Solution& greedy) {
    if (greedy.collision_free) {
      fallback_error_ = greedy.error;
    }
  }
  // The obstacle-free check that follows an exhausted search must not offer its (possibly
  // colliding) ends as answers.
  void StopRecordingFallback() { record_fallback_ = false; }
  bool exhausted() const { return exhausted_; }
  bool timed_out() const { return timed_out_; }
  int64_t nodes() const { return nodes_; }
  bool helped() const { return helped_; }
  const Pose2& base() const { return base_; }

 private:
  // The paper's score of module i in `state` (proximal frame `proximal`, distal `distal`):
  // K_o * rho of the modules after it at the target.
  double Score(int i, int state, const Pose2& proximal, const Pose2& distal,
               const ObstacleField* obstacles) const {
    const double density = s_.densities_.AfterModule(i).Lookup(distal.Between(target_));
    if (obstacles == nullptr || avoidance_ == Avoidance::kNone) return density;
    const double strength = ObstacleStrength(obstacles->Count(i, state, proximal, avoidance_),
                                             options_.solve.weights, avoidance_);
    return ObstacleFactor(strength) * density;
  }

  // The children of module i below the proximal frame, pruned and in the order of the score.
  void Expand(int i, const Pose2& proximal, const ObstacleField* obstacles) {
    const size_t width = s_.max_states_;
    const size_t d = static_cast<size_t>(i);
    proximal_[d] = proximal;
    Child* children = &children_[d * width];
    const Module& module = s_.manipulator_.module(i);
    int count = 0;
    // A child found exhausted before costs neither its body test nor its score. Leaves are
    // cheaper to test than to look up.
    const bool remembered = !IsLeaf(i + 1);
    for (size_t st = 0; st < module.states.size(); ++st) {
      const Pose2 distal = proximal * module.states[st].transform;
      if (!MayReach(i + 1, distal)) continue;
      if (remembered && memo_->Contains(i + 1, distal)) continue;
      const int state = static_cast<int>(st);
      if (obstacles != nullptr && obstacles->BodyCollides(i, state, proximal)) continue;
      children[count++] = {ordered_ ? Score(i, state, proximal, distal, obstacles) : 0.0, state,
                           distal};
    }
    if (ordered_) {
      SortChildren(children, count);
    } else if (reverse_) {
      std::reverse(children, children + count);
    }
    counts_[d] = count;
    next_[d] = 0;
  }

  // Meet in the middle: the modules `first`..P-1 (the reach table's index) below
  // proximal_[first], every configuration ending within tolerance, checked exactly (forward
  // kinematics, error, bodies). true when one is collision-free (states_ completed).
  bool Match(int first, const ObstacleField* obstacles) {
    const Pose2& proximal = proximal_[static_cast<size_t>(first)];
    matches_.clear();
    s_.reach_->IndexedMatches(proximal.Between(target_), tol_, l2_, matches_,
                              std::numeric_limits<size_t>::max());
    // In code order, configurations that share their first modules come together: a body
    // that collides rules out every match that shares it, and frames are shared as well.
    if (obstacles != nullptr) std::sort(matches_.begin(), matches_.end());
    const int m = p_ - first;
    int* const tail = states_.data() + first;
    match_frames_.resize(static_cast<size_t>(m + 1));
    match_frames_[0] = proximal;
    previous_.assign(static_cast<size_t>(m), -1);
    int collides_at = m;  // the previous match's first colliding module (m: none)
    for (size_t k = 0; k < matches_.size(); ++k) {
      if ((k & 1023) == 1023 && Interrupted(obstacles)) return false;
      s_.reach_->DecodeIndexed(matches_[k], tail);
      int common = 0;
      while (common < m && tail[common] == previous_[static_cast<size_t>(common)]) ++common;
      std::copy_n(tail, m, previous_.begin());
      if (common > collides_at) continue;  // shares the colliding body
      if (obstacles != nullptr) RememberMatchedFrames(first, common, collides_at);
      collides_at = m;
      for (int j = common; j < m; ++j) {
        const size_t jj = static_cast<size_t>(j);
        const int state = tail[j];
        // A frame met below another junction, with every match from it failed there.
        if (obstacles != nullptr && j > common && memo_->Contains(first + j, match_frames_[jj])) {
          collides_at = j;
          break;
        }
        if (obstacles != nullptr && obstacles->BodyCollides(first + j, state, match_frames_[jj])) {
          collides_at = j;
          break;
        }
        match_frames_[jj + 1] =
            match_frames_[jj] *
            s_.manipulator_.module(first + j).states[static_cast<size_t>(state)].transform;
      }
      if (collides_at == m &&
          PoseError(match_frames_[static_cast<size_t>(m)], target_, l2_) <= tol_) {
        return true;
      }
    }
    if (obstacles != nullptr) RememberMatchedFrames(first, 0, collides_at);
    return false;
  }

  // The matches that shared the previous match's frames deeper than `common` have all failed:
  // every configuration from those frames that ends within tolerance collides. Frames up to
  // `valid` (the last one computed) are remembered; the junction (0) is the caller's.
  void RememberMatchedFrames(int first, int common, int valid) {
    const int m = p_ - first;
    for (int j = std::max(common + 1, 1); j <= std::min(valid, m - 1); ++j) {
      memo_->Insert(first + j, match_frames_[static_cast<size_t>(j)]);
    }
  }

  // The last module below proximal_[P-1]: true when some state ends within tolerance with a
  // collision-free body (states_ completed with the one of least error). Collision-free ends
  // beyond tolerance improve the fallback answer.
  bool Leaf(const ObstacleField* obstacles) {
    const Pose2& proximal = proximal_[static_cast<size_t>(p_ - 1)];
    const Module& module = s_.manipulator_.module(p_ - 1);
    int best_state = -1;
    double best_error = std::numeric_limits<double>::infinity();
    for (size_t st = 0; st < module.states.size(); ++st) {
      const double error = PoseError(proximal * module.states[st].transform, target_, l2_);
      if (error >= best_error) continue;
      if (error > tol_ && (!record_fallback_ || error >= fallback_error_)) continue;
      const int state = static_cast<int>(st);
      if (obstacles != nullptr && obstacles->BodyCollides(p_ - 1, state, proximal)) continue;
      if (error > tol_) {
        fallback_error_ = error;
        fallback_states_.assign(states_.begin(), states_.end());
        fallback_states_.back() = state;
        continue;
      }
      best_error = error;
      best_state = state;
    }
    if (best_state < 0) return false;
    states_.back() = best_state;
    return true;
  }

  const Searcher& s_;
  const Pose2 target_;
  const ObstacleField* obstacles_;
  const SearchOptions& options_;
  const Pose2 base_;  // the options' base, or the manipulator's
  const int p_;
  const double tol_;
  const double l2_;
  const Avoidance avoidance_;
  const bool table_usable_;
  const int match_depth_;  // the depth at which the index matches the rest; P: never
  const Clock::time_point deadline_;
  Clock::time_point helper_start_;  // when a helper may start; max: never

  std::vector<Child> children_;  // row d: the children of module d
  std::vector<int> counts_;
  std::vector<int> next_;
  std::vector<int> states_;
  std::vector<Pose2> proximal_;
  std::vector<int> fallback_states_;
  std::vector<uint32_t> matches_;
  std::vector<Pose2> match_frames_;  // frames of the match being checked, from its proximal
  std::vector<int> previous_;        // states of the previous match
  internal::FrameMemo own_memo_;
  internal::FrameMemo* memo_ = &own_memo_;  // exhausted nodes of the search on *memo_field_
  std::optional<const ObstacleField*> memo_field_;
  double fallback_error_ = std::numeric_limits<double>::infinity();
  bool record_fallback_ = true;
  bool ordered_ = true;
  bool exhausted_ = false;
  bool timed_out_ = false;
  bool interrupted_ = false;       // by the budget, the helper's proof or (a helper's) stop
  bool proved_by_helper_ = false;  // the helper exhausted the tree of this DepthFirst
  bool reverse_ = false;           // a helper: children in reverse state order
  bool helped_ = false;            // a helper has joined this search
  bool helper_allowed_ = false;    // in this DepthFirst
  int64_t nodes_ = 0;

  // What a search and its helper share.
  struct HelperControl {
    std::atomic<bool> stop{false};
    std::atomic<bool> proved{false};  // the helper covered the tree: no solution
  };
  class Helper;
  const HelperControl* helper_of_ = nullptr;  // a helper: its search's control
  std::unique_ptr<Helper> helper_;            // last: stopped before the memo goes
};

// A second thread on the same tree and memo, children in reverse state order: it meets the
// calling thread's search from the other end, each skipping what the other exhausted.
class Searcher::Run::Helper {
 public:
  Helper(const Run& search, const ObstacleField* obstacles)
      : run_(search.s_, search.target_, search.obstacles_, search.options_) {
    run_.helper_of_ = &control_;
    run_.memo_ = search.memo_;
    run_.memo_field_ = obstacles;
    run_.reverse_ = true;
    thread_ = std::thread([this, obstacles] { Work(obstacles); });
  }
  Helper(const Helper&) = delete;
  Helper& operator=(const Helper&) = delete;
  ~Helper() {
    control_.stop.store(true, std::memory_order_relaxed);
    thread_.join();
    running_helpers.fetch_sub(1, std::memory_order_relaxed);
  }

  bool proved() const { return control_.proved.load(std::memory_order_relaxed); }

 private:
  void Work(const ObstacleField* obstacles) {
    try {
      if (!run_.SearchTree(obstacles, 0, /*ordered=*/false) && run_.exhausted_) {
        control_.proved.store(true, std::memory_order_relaxed);
      }
    } catch (const std::exception&) {
      // (out of memory) the calling thread searches on alone
    }
  }

  HelperControl control_;
  Run run_;
  std::thread thread_;
};

Searcher::Run::~Run() = default;

bool Searcher::Run::Interrupted(const ObstacleField* obstacles) {
  if (helper_of_ != nullptr) {
    interrupted_ = helper_of_->stop.load(std::memory_order_relaxed);
    return interrupted_;
  }
  const Clock::time_point now = Clock::now();
  if (now >= deadline_) {
    timed_out_ = interrupted_ = true;
  } else if (helper_ != nullptr) {
    interrupted_ = proved_by_helper_ = helper_->proved();
  } else if (helper_allowed_ && now >= helper_start_) {
    StartHelper(obstacles);
  }
  return interrupted_;
}

void Searcher::Run::StartHelper(const ObstacleField* obstacles) {
  if (running_helpers.fetch_add(1, std::memory_order_relaxed) >=
      helper_limit.load(std::memory_order_relaxed)) {
    running_helpers.fetch_sub(1, std::memory_order_relaxed);
    return;  // asked again at the next poll
  }
  try {
    // The memo at its bound: two threads fill it twice as fast, and the longest proofs need it all.
    memo_->Share();
    helper_ = std::make_unique<Helper>(*this, obstacles);
    helped_ = true;
  } catch (const std::exception&) {
    // (no thread or no memory for the shared memo) this search goes on alone
    running_helpers.fetch_sub(1, std::memory_order_relaxed);
    helper_start_ = Clock::time_point::max();
  }
}

Searcher::Searcher(const Manipulator& manipulator, const SectionDensities& densities,
                   const ReachTable* reach)
    : manipulator_(manipulator),
      densities_(densities),
      reach_(reach),
      solver_(manipulator, densities) {
  if (reach != nullptr && (reach->num_modules() != manipulator.num_modules() ||
                           reach->model_fingerprint() != ModelFingerprint(manipulator))) {
    throw std::invalid_argument("searcher: the reach table was built for another manipulator");
  }
  const int p = manipulator.num_modules();
  suffix_reach_.assign(static_cast<size_t>(p + 1), 0.0);
  for (int i = p - 1; i >= 0; --i) {
    suffix_reach_[static_cast<size_t>(i)] =
        suffix_reach_[static_cast<size_t>(i + 1)] + manipulator.module(i).Reach();
  }
  for (const Module& m : manipulator.modules())
    max_states_ = std::max(max_states_, m.states.size());
}

SearchResult Searcher::Search(const Pose2& target, const ObstacleField* obstacles,
                              const SearchOptions& options) const {
  const auto start = Clock::now();
  ValidateSearchOptions(options);
  SearchResult result;
  // The greedy pass validates the target and the options.
  result.solution = solver_.Solve(target, obstacles, options.solve);
  Run run(*this, target, obstacles, options);
  // Every path ends here, once: the result moves out (returning the captured reference by
  // value would copy the solution's vectors, two allocations on every served solve).
  auto finish = [&](Verdict verdict) {
    result.verdict = verdict;
    result.nodes = run.nodes();
    result.helped = run.helped();
    result.solution.solve_time = Clock::now() - start;
    return std::move(result);
  };
  if (result.solution.converged) return finish(Verdict::kConverged);
  run.SetFallback(result.solution);

  auto adopt = [&](const std::vector<int>& states) {
    result.solution = internal::FoundSolution(manipulator_, states, target, options.solve);
  };

  bool found = false;
  switch (options.mode) {
    case SearchMode::kGreedy:
      if (!run.MayReach(0, run.base())) return finish(Verdict::kUnreachable);
      return finish(Verdict::kNotFound);
    case SearchMode::kBeam:
      found = run.Beam(options.beam_width);
      if (found) {
        adopt(run.states());
        return finish(Verdict::kConverged);
      }
      if (!run.MayReach(0, run.base())) return finish(Verdict::kUnreachable);
      return finish(Verdict::kNotFound);
    case SearchMode::kDepthFirst:
      break;
  }

  found = run.PhasedDepthFirst(obstacles);
  if (found) {
    adopt(run.states());
    return finish(Verdict::kConverged);
  }
  if (run.has_fallback()) adopt(run.fallback_states());
  if (!run.exhausted()) return finish(Verdict::kNotFound);
  result.exhausted = true;
  if (obstacles == nullptr) return finish(Verdict::kUnreachable);
  // No collision-free configuration exists. Whether any reaches the target at all tells the
  // caller to move the obstacles or the target.
  run.StopRecordingFallback();
  if (run.PhasedDepthFirst(nullptr)) return finish(Verdict::kBlocked);
  return finish(run.exhausted() ? Verdict::kUnreachable : Verdict::kNotFound);
}

}  // namespace densik
