// densik-loadtest --paths: --concurrency streams play whole paths in order, stream c the
// paths c, c + N, c + 2N, ..., each path on a stream of its own (PathFollower), one waypoint
// in flight per stream (closed loop).
#pragma once

#include "config.h"
#include "loops.h"
#include "recorder.h"
#include "workload.h"

namespace densik::loadtest {

/// Plays w.paths within `limits` (waypoints and time): each answer goes to `recorder` and to
/// its path tally. A failed waypoint ends its path.
void RunPathStreams(const Workload& w, const Config& config, Limits limits, Recorder& recorder);

}  // namespace densik::loadtest
