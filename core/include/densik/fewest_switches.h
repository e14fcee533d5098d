// The switch objective of a controller: among the collision-free configurations within
// tolerance, the one that changes the fewest modules from the present configuration (ties:
// the smaller error). Every state change is a physical switch of an actuator, so a controller
// following a target that moves a little wants as few as possible.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "densik/search.h"

namespace densik {

/// Modules whose states differ between two configurations of the same length.
int CountSwitches(std::span<const int> from, std::span<const int> to);

/// Whether a collision-free configuration within tolerance may be the answer, e.g. because it
/// has a safe transition from the present configuration.
using ConfigurationFilter = std::function<bool(std::span<const int> states)>;

/// The answer of a fewest-switches search.
struct SwitchSearchResult {
  /// The solution (converged when one was found), its verdict and the nodes expanded (by the
  /// switch search and the ordinary search together).
  SearchResult search;
  /// Modules of the solution that differ from the present configuration.
  int switches = 0;
  /// The search proved that no collision-free configuration within tolerance changes fewer
  /// modules (true only for a converged solution); with a filter, none that it accepts.
  bool minimal = false;
  /// The solution passed the filter (true without one). A converged solution the filter
  /// refused is the ordinary search's, returned when no accepted one was found.
  bool accepted = true;
};

/// Searches by increasing switch count k = 0, 1, 2, ...: at level k a depth-first search over
/// the configurations that differ from `current` in at most k modules, pruned by collisions and
/// by the searcher's reachability bound, the rest of a chain that may switch no more taken as
/// it is in O(1). The first level with a solution gives the fewest switches; the ordinary
/// search of `options` (run when the cheap levels find nothing) gives an upper bound and the
/// verdict. With SearchMode::kDepthFirst and no node budget every level up to the answer is
/// exhausted, which proves the minimum (unless the time budget cuts a level short); with a
/// node budget, or another mode, the levels after the cheap ones are capped and the answer is
/// the best found.
/// With `accept`, only configurations it accepts count as solutions of a level (the ordinary
/// search's answer bounds the levels only when accepted).
/// @throws std::invalid_argument when `current` has a wrong length or a state out of range,
///         or on invalid options or target (as Searcher::Search).
SwitchSearchResult SearchFewestSwitches(const Searcher& searcher, const Pose2& target,
                                        const ObstacleField* obstacles,
                                        const SearchOptions& options, std::span<const int> current,
                                        const ConfigurationFilter& accept = {});

}  // namespace densik
