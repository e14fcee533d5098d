// Answers in both directions: the server writes a solution (and what its search proved) into a
// SolveResponse, a client reads the solution back; and PutObstacleMap's answer.
#pragma once

#include <span>

#include <cstdint>

#include "densik/manipulator.h"
#include "densik/se2.h"
#include "densik/search.h"
#include "densik/solver.h"
#include "densik/transition.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/digest.h"

namespace densik::wire {

/// The outcome of a search (OUTCOME_UNREACHABLE when the target position lies farther from
/// the base than the reach plus the tolerance, or the search proved it unreachable). The base
/// is the options' (SolveOptions::base), else the manipulator's.
v1::Outcome ClassifyOutcome(const SearchResult& result, const Pose2& target,
                            const Manipulator& manipulator, const SolveOptions& options);

/// Fills a response from a solution and its outcome.
void FromSolution(const Solution& solution, v1::Outcome outcome, v1::SolveResponse* out);

/// FromSolution of the result's solution, plus its verdict and search nodes.
void FromSearchResult(const SearchResult& result, v1::Outcome outcome, v1::SolveResponse* out);

/// The switches of an answer against the request's present configuration (nothing when it
/// gave none), and whether the search proved them fewest.
void SetSwitches(std::span<const int> current, const Solution& solution, bool minimal,
                 v1::SolveResponse* out);

/// The planned transition of an answer (SolveOptions.plan_transition).
void SetTransition(const Transition& transition, v1::SolveResponse* out);

/// The solution a response holds: states, frames (whole triples only), end pose, error,
/// collision_free, first_colliding_module, converged and solve_time (the server's).
void FromResponse(const v1::SolveResponse& response, Solution* out);

/// The answer of a stored (or already present) map.
void ToPutObstacleMapResponse(const Digest& id, bool already_present, uint64_t bytes,
                              v1::PutObstacleMapResponse* out);

}  // namespace densik::wire
