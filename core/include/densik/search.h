// Search modes beyond the paper's single greedy pass: depth-first search with backtracking
// ordered by the paper's score, pruned by exact collision tests and by a conservative
// reachability table, remembering the (depth, frame) nodes it has exhausted, and a beam search
// over partial chains. With no budget the depth-first search is exact: it finds a
// collision-free configuration within tolerance whenever one exists, and proves that none does
// otherwise.
#pragma once

#include <chrono>
#include <cstdint>
#include <string_view>

#include "densik/reach.h"
#include "densik/solver.h"

namespace densik {

/// How module states are chosen.
enum class SearchMode {
  /// The paper's greedy pass (eqs. 8-13), unchanged: Solver::Solve.
  kGreedy,
  /// The greedy pass first; when it does not converge, a depth-first search over every
  /// configuration, children in the order of the paper's score, colliding bodies and
  /// sections that cannot reach the target within tolerance pruned. Exhaustive unless a
  /// budget stops it.
  kDepthFirst,
  /// The greedy pass first; when it does not converge, a beam search: at each module the
  /// beam_width best collision-free partial chains by the paper's score survive.
  kBeam,
};

/// What a search established about the target.
enum class Verdict {
  /// A collision-free configuration within tolerance was found (the solution).
  kConverged,
  /// None was found, but the search was cut short (a budget, or a mode that is not
  /// exhaustive): one may exist.
  kNotFound,
  /// No configuration reaches the target within tolerance, even without obstacles (proved).
  kUnreachable,
  /// Configurations reach the target within tolerance, but every one of them collides
  /// (proved).
  kBlocked,
};

std::string_view VerdictName(Verdict verdict);
std::string_view SearchModeName(SearchMode mode);

/// Options of one search.
struct SearchOptions {
  SearchMode mode = SearchMode::kDepthFirst;
  /// Avoidance variant of the greedy pass and of the ordering score; tolerance, weights, L^2.
  SolveOptions solve;
  /// kBeam: partial chains kept per module (>= 1).
  int beam_width = 16;
  /// kDepthFirst: most partial chains expanded after the greedy pass; 0 = no bound.
  int64_t node_budget = 0;
  /// kDepthFirst: expansions whose children are ordered by the paper's score (which finds
  /// solutions early); 0 = all. After them the search starts over in state order, pruned the
  /// same way but with no density or sector work per child: the cheapest way to finish an
  /// exhaustive search, which either finds a solution or proves there is none.
  int64_t ordered_nodes = 0;
  /// Wall-clock bound on the search after the greedy pass; 0 = no bound. When it runs out the
  /// best answer found so far is returned with Verdict::kNotFound.
  std::chrono::nanoseconds time_budget{0};
  /// kDepthFirst: when the search has run this long (after the greedy pass), a second thread
  /// searches the same tree from its other end, sharing the record of exhausted nodes, so that
  /// a proof that no configuration exists comes sooner; 0 = never. At most SearchHelperLimit()
  /// helpers run in the process at once (a search finding none free goes on alone). A
  /// converged answer is the calling thread's, the same with or without the helper; the
  /// expansions counted and the fallback answer of a search that finds none may differ.
  std::chrono::nanoseconds helper_after{0};
};

/// The most helper threads (SearchOptions::helper_after) running at once in the process;
/// default: one per hardware thread but one. 0 turns helpers off. Thread-safe.
/// @throws std::invalid_argument when negative.
void SetSearchHelperLimit(int most);
int SearchHelperLimit();

/// Named presets. fast: the paper's greedy ABC. balanced: depth-first ordered by score with a
/// budget of 64 expansions. exact: depth-first without a budget, ordered by score for its first
/// expansions, then in state order until it has found a solution or proved there is none, with
/// a helper thread after 2 ms.
enum class SearchPreset { kFast, kBalanced, kExact };
SearchOptions PresetOptions(SearchPreset preset);
std::string_view PresetName(SearchPreset preset);

/// The answer of a search: the best solution found (converged when one was found; else the
/// collision-free one of least error seen, else the greedy pass's) and what was proved.
struct SearchResult {
  Solution solution;
  Verdict verdict = Verdict::kNotFound;
  int64_t nodes = 0;       ///< Partial chains expanded after the greedy pass.
  bool exhausted = false;  ///< The search covered every configuration it did not prune.
  bool helped = false;     ///< A helper thread joined the search (SearchOptions::helper_after).
};

/// Searches on one manipulator's densities and (optionally) its reachability table. Without a
/// table (or for a tolerance above the table's) only the distance bound prunes, which is still
/// exact but slower. Holds references; Search is const and thread-safe.
class Searcher {
 public:
  /// @throws std::invalid_argument when the densities or the table belong to another
  ///         manipulator.
  Searcher(const Manipulator& manipulator, const SectionDensities& densities,
           const ReachTable* reach = nullptr);

  /// @throws std::invalid_argument on invalid options or target (as Solver::Solve).
  SearchResult Search(const Pose2& target, const ObstacleField* obstacles = nullptr,
                      const SearchOptions& options = {}) const;

  const Solver& solver() const { return solver_; }
  const ReachTable* reach() const { return reach_; }

 private:
  class Run;
  const Manipulator& manipulator_;
  const SectionDensities& densities_;
  const ReachTable* reach_;
  Solver solver_;
  std::vector<double> suffix_reach_;  // suffix_reach_[i]: reach of the modules i..P-1
  size_t max_states_ = 0;             // most states of any module
};

}  // namespace densik
