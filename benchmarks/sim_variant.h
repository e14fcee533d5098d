// The variants densik-sim runs: the paper's NONE, A, AB, ABC and the search modes.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "densik/search.h"
#include "densik/solver.h"

namespace densik::sim {

struct Variant {
  std::string name;
  Avoidance avoidance;
  bool uses_obstacles;
  bool search = false;  // a search mode of densik::Searcher rather than the paper's pass
  SearchOptions search_options;
};

/// The paper's NONE, A, AB, ABC; the search modes (ABC ordering, with obstacles): BEAM<width>,
/// DFS<node budget>, BALANCED, EXACT; a search mode with -FREE ignores the obstacles.
std::optional<Variant> ParseVariant(const std::string& name);

/// A comma-separated list of variant names, or "all".
/// @throws std::invalid_argument naming the first unknown variant.
std::vector<Variant> ParseVariantList(const std::string& list);

}  // namespace densik::sim
