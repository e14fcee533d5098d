// One phase of densik-loadtest: its warm-up, then the measured calls of each method,
// alternating in rounds when more than one method is measured.
#pragma once

#include <string>
#include <vector>

#include "config.h"
#include "recorder.h"
#include "workload.h"

namespace densik::loadtest {

// Measures each method (the load and, with --compare-ping, Ping) after its warm-up. With more
// than one method the measurement alternates between them in --rounds slices, so that both see
// the same background load on a shared machine.
std::vector<PhaseResult> Measure(const std::vector<std::string>& methods, const Workload& w,
                                 const Config& config);

}  // namespace densik::loadtest
