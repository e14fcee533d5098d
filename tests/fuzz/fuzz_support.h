// Shared pieces of the libFuzzer targets (tests/fuzz/README in docs/FUZZING.md): a tiny
// engine built once per process, and a check that aborts with a message, so that a broken
// invariant is a finding in every build (the fuzz build and the plain replay tests alike).
#pragma once

#include <optional>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "densik/manipulator.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "engine.h"
#include "metrics.h"

#define DENSIK_FUZZ_CHECK(condition)                                                              \
  do {                                                                                            \
    if (!(condition)) {                                                                           \
      std::fprintf(stderr, "%s:%d: fuzz invariant failed: %s\n", __FILE__, __LINE__, #condition); \
      std::abort();                                                                               \
    }                                                                                             \
  } while (false)

namespace densik::fuzz {

/// The limits the fuzz engine runs with: small, so that an iteration stays fast, and small
/// enough that the fuzzer reaches both sides of every limit check.
wire::RequestLimits FuzzLimits();

/// One engine per process holding "paper-4" (the default) and "paper-6" with their densities,
/// one worker thread and a 4 MiB map cache. Built on first use (from LLVMFuzzerInitialize).
server::Engine& FuzzEngine();

/// A 12 x 8 grid at 0.5 with a wall, which the solve target registers at start-up so that map
/// ids can hit it (its id is in the seed corpus).
OccupancyGrid KnownGrid(bool outside_occupied);

/// The manipulator of the density cache target: four short revolute modules of three states
/// (18 degrees apart, length 0.3), so that its cache file is a few kilobytes and its first
/// section is not among the two that the reader compares with a fresh build.
Manipulator CacheManipulator();

/// Checks a successful solve's response against the request's manipulator: one state per
/// module within range, finite numbers, a known outcome, and the collision verdict equal to
/// the exact test of core/collision.h on `grid` (nullptr: free space, always collision-free).
void CheckResponse(const server::LoadedManipulator& manipulator, const OccupancyGrid* grid,
                   const v1::SolveResponse& response,
                   const std::optional<Pose2>& base = std::nullopt);

}  // namespace densik::fuzz
