// grpc.health.v1.Health, implemented here rather than with gRPC's default service so that the
// server answers NOT_SERVING from its very first call until the densities are resident, and
// so that Watch streams end at shutdown instead of holding the drain up.
#pragma once

#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"

namespace densik::server {

class HealthService final : public grpc::health::v1::Health::CallbackService {
 public:
  using ServingStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;

  /// @param services the names answered besides "" (the server as a whole); all start
  ///        NOT_SERVING.
  explicit HealthService(const std::vector<std::string>& services);

  /// Sets every service's status and notifies the watchers. Ignored after Shutdown().
  void SetServing(bool serving);
  /// NOT_SERVING for good; ends every Watch stream (after it has seen NOT_SERVING).
  void Shutdown();
  /// Watch streams not yet done (a drain waits for them to end).
  size_t active_watches();

  grpc::ServerUnaryReactor* Check(grpc::CallbackServerContext* context,
                                  const grpc::health::v1::HealthCheckRequest* request,
                                  grpc::health::v1::HealthCheckResponse* response) override;
  grpc::ServerWriteReactor<grpc::health::v1::HealthCheckResponse>* Watch(
      grpc::CallbackServerContext* context,
      const grpc::health::v1::HealthCheckRequest* request) override;

 private:
  class Watcher;
  ServingStatus StatusLocked(const std::string& service) const;

  std::mutex mutex_;
  std::map<std::string, ServingStatus> status_;
  std::set<Watcher*> watchers_;
  bool shut_down_ = false;
};

}  // namespace densik::server
