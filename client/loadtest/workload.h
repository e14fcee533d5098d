// The workload shared by every phase of densik-loadtest (clients, map, settings, targets,
// prebuilt requests), the issuer of each unary method's calls, and the SolveStream callers.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "densik/client.h"
#include "loops.h"

namespace densik::loadtest {

// The workload shared by every phase.
struct Workload {
  // One client per connection; call i goes over clients[i % size].
  std::vector<std::unique_ptr<densik::Client>> clients;
  densik::Client& ClientOf(int64_t i) const {
    return *clients[static_cast<size_t>(i) % clients.size()];
  }
  densik::ObstacleMap map;
  densik::SolveSettings settings;
  std::vector<densik::Pose2> targets;
  int batch_size = 1000;
  std::chrono::duration<double> timeout{10};

  densik::Deadline Deadline() const {
    return std::chrono::system_clock::now() +
           std::chrono::duration_cast<std::chrono::system_clock::duration>(timeout);
  }
  const densik::Pose2& Target(int64_t i) const {
    return targets[static_cast<size_t>(i) % targets.size()];
  }

  // Requests built once, so that the load generator takes little CPU from a server on the same
  // machine: one Solve per target, and consecutive slices of the targets for SolveBatch.
  std::vector<std::shared_ptr<const densik::v1::SolveRequest>> solve_requests;
  std::vector<std::shared_ptr<const densik::v1::SolveBatchRequest>> batch_requests;

  /// The prebuilt requests `method` sends.
  void BuildRequests(const std::string& method);
};

/// Issues one call of `method` ("ping", "solve" or "batch") over the workload.
Issuer MakeIssuer(const std::string& method, const Workload& w);

/// SolveStream: one session per concurrent caller, each a thread sending a target and waiting
/// for its answer. Open loop: caller c sends the calls due at start + (k * N + c) / rate.
void RunStream(const Workload& w, const Config& config, Limits limits, bool open_loop,
               Recorder& recorder);

}  // namespace densik::loadtest
