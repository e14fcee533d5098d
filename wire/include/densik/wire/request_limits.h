// The limits a request must stay within, set by the server's flags and checked while a
// request is read (request_validation.h).
#pragma once

#include <cstdint>

#include "densik/search.h"
#include "densik/sectors.h"

namespace densik::wire {

/// Limits a request must stay within.
struct RequestLimits {
  /// Largest width * height of a grid (inline or uploaded).
  int64_t max_grid_cells = int64_t{1} << 24;
  /// Most targets in one SolveBatch.
  int max_batch = 10000;
  /// The search preset of requests that name none.
  SearchPreset default_preset = SearchPreset::kBalanced;
  /// Time budget of a search whose request sets none, in milliseconds (> 0).
  double default_time_budget_ms = 20.0;
  /// Largest time budget a request may ask for, in milliseconds.
  double max_time_budget_ms = 1000.0;
  /// Widest beam a request may ask for.
  int max_beam_width = 1024;
  /// Most SolveStream calls open at once (over all clients); one more is refused with
  /// RESOURCE_EXHAUSTED.
  int max_streams = 256;
  /// The widest sectors of the server's manipulators: a grid is checked padded for them.
  SectorSpec widest_sectors;
};

}  // namespace densik::wire
