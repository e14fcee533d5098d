#include "densik/results.h"

#include <utility>

#include "densik/wire/response.h"

namespace densik {

SolveResult ToSolveResult(grpc::Status status, const v1::SolveResponse& response) {
  SolveResult out;
  out.status = std::move(status);
  if (!out.status.ok()) return out;
  wire::FromResponse(response, &out.solution);
  out.outcome = response.outcome();
  out.verdict = response.verdict();
  out.search_nodes = response.search_nodes();
  if (response.has_switches()) out.switches = response.switches();
  out.switches_minimal = response.switches_minimal();
  out.transition_status = response.transition_status();
  for (const v1::Switch& s : response.transition()) {
    out.transition.push_back({s.module(), s.from_state(), s.to_state()});
  }
  return out;
}

BatchResult ToBatchResult(grpc::Status status, const v1::SolveBatchResponse& response) {
  BatchResult out;
  out.status = std::move(status);
  if (!out.status.ok()) return out;
  out.results.reserve(static_cast<size_t>(response.results_size()));
  for (const v1::SolveResponse& r : response.results()) {
    out.results.push_back(ToSolveResult(grpc::Status::OK, r));
  }
  out.server_wall_time_us = response.wall_time_us();
  return out;
}

PathAnswer ToPathAnswer(grpc::Status status, const v1::SolvePathResponse& response) {
  PathAnswer out;
  out.status = std::move(status);
  if (!out.status.ok()) return out;
  out.waypoints.reserve(static_cast<size_t>(response.waypoints_size()));
  for (const v1::SolveResponse& r : response.waypoints()) {
    out.waypoints.push_back(ToSolveResult(grpc::Status::OK, r));
  }
  out.converged_waypoints = response.converged_waypoints();
  out.total_switches = response.total_switches();
  out.server_wall_time_us = response.wall_time_us();
  return out;
}

}  // namespace densik
