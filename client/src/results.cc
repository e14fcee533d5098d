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

}  // namespace densik
