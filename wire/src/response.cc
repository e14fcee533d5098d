#include "densik/wire/response.h"

#include <chrono>
#include <cmath>

#include "densik/fewest_switches.h"
#include "densik/wire/enums.h"
#include "densik/wire/geometry.h"

namespace densik::wire {

v1::Outcome ClassifyOutcome(const SearchResult& result, const Pose2& target,
                            const Manipulator& manipulator, const SolveOptions& options) {
  const Solution& solution = result.solution;
  const Pose2& base = options.base ? *options.base : manipulator.base();
  const double distance = std::hypot(target.x() - base.x(), target.y() - base.y());
  if (distance > manipulator.Reach() + options.tolerance ||
      result.verdict == Verdict::kUnreachable) {
    return v1::OUTCOME_UNREACHABLE;
  }
  if (solution.converged) return v1::OUTCOME_CONVERGED;
  if (!solution.collision_free) return v1::OUTCOME_COLLISION;
  return v1::OUTCOME_NOT_CONVERGED;
}

void FromSolution(const Solution& solution, v1::Outcome outcome, v1::SolveResponse* out) {
  out->mutable_states()->Assign(solution.states.begin(), solution.states.end());
  google::protobuf::RepeatedField<double>& frames = *out->mutable_frames();
  // Reserved, then appended: no zero fill of values written right after.
  frames.Clear();
  frames.Reserve(3 * static_cast<int>(solution.frames.size()));
  for (const Pose2& frame : solution.frames) {
    frames.AddAlreadyReserved(frame.x());
    frames.AddAlreadyReserved(frame.y());
    frames.AddAlreadyReserved(frame.theta());
  }
  ToWire(solution.end_effector, out->mutable_end_effector());
  out->set_error(solution.error);
  out->set_collision_free(solution.collision_free);
  out->set_converged(solution.converged);
  out->set_solve_time_us(std::chrono::duration<double, std::micro>(solution.solve_time).count());
  out->set_outcome(outcome);
  out->set_first_colliding_module(solution.first_colliding_module);
}

void FromSearchResult(const SearchResult& result, v1::Outcome outcome, v1::SolveResponse* out) {
  FromSolution(result.solution, outcome, out);
  out->set_verdict(ToWire(result.verdict));
  out->set_search_nodes(result.nodes);
}

void SetSwitches(std::span<const int> current, const Solution& solution, bool minimal,
                 v1::SolveResponse* out) {
  if (current.empty()) return;
  out->set_switches(CountSwitches(current, solution.states));
  out->set_switches_minimal(minimal);
}

void SetTransition(const Transition& transition, v1::SolveResponse* out) {
  out->set_transition_status(ToWire(transition.status));
  for (const Switch& s : transition.switches) {
    v1::Switch* wire = out->add_transition();
    wire->set_module(s.module);
    wire->set_from_state(s.from_state);
    wire->set_to_state(s.to_state);
  }
}

void FromResponse(const v1::SolveResponse& response, Solution* out) {
  out->states.assign(response.states().begin(), response.states().end());
  // Whole triples only: a server that sent a partial one would not make this read past the end.
  const int num_frames = response.frames_size() / 3;
  out->frames.clear();
  out->frames.reserve(static_cast<size_t>(num_frames));
  for (int k = 0; k < num_frames; ++k) {
    out->frames.emplace_back(response.frames(3 * k), response.frames(3 * k + 1),
                             response.frames(3 * k + 2));
  }
  out->end_effector = FromWire(response.end_effector());
  out->error = response.error();
  out->collision_free = response.collision_free();
  out->first_colliding_module = response.first_colliding_module();
  out->converged = response.converged();
  out->solve_time = std::chrono::nanoseconds(std::llround(response.solve_time_us() * 1000.0));
}

void ToPutObstacleMapResponse(const Digest& id, bool already_present, uint64_t bytes,
                              v1::PutObstacleMapResponse* out) {
  out->set_map_id(ToHex(id));
  out->set_already_present(already_present);
  out->set_bytes(bytes);
}

}  // namespace densik::wire
