// densik-health-probe: waits until a gRPC server's health reports SERVING (exit 0), or gives up
// after --timeout seconds (exit 1). For scripts and container health checks.
#include <grpcpp/grpcpp.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "densik/client.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "tls_flags.h"

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051";
  std::string service;
  double timeout_s = 10.0;
  double interval_s = 0.02;
  CLI::App app{"densik-health-probe: wait for grpc.health.v1 SERVING"};
  app.add_option("--server", server, "HOST:PORT")->capture_default_str();
  app.add_option("--service", service, "service name (empty: the server as a whole)");
  app.add_option("--timeout", timeout_s, "give up after this many seconds")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--interval", interval_s, "seconds between checks")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  densik::tools::TlsFlags tls_flags;
  densik::tools::AddTlsFlags(app, tls_flags);
  CLI11_PARSE(app, argc, argv);
  densik::TlsOptions tls;
  try {
    tls = tls_flags.Load();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "densik-health-probe: %s\n", e.what());
    return 2;
  }

  const auto start = std::chrono::steady_clock::now();
  const auto give_up = start + std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000));
  std::string last = "no answer";
  // Bounded by the timeout: each check has its own deadline within it.
  while (std::chrono::steady_clock::now() < give_up) {
    // A fresh channel (with its own subchannel) per attempt: a channel whose first connection
    // failed, because the server was not listening yet, waits out gRPC's reconnect backoff
    // (1 s and growing) before it tries again.
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    auto stub = grpc::health::v1::Health::NewStub(densik::CreateChannel(server, tls, args));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(500));
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = stub->Check(&context, request, &response);
    if (status.ok() && response.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
      std::printf("%s SERVING after %.3f s\n", server.c_str(),
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      return 0;
    }
    last = status.ok()
               ? grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status())
               : status.error_message();
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int64_t>(interval_s * 1000)));
  }
  std::fprintf(stderr, "%s not SERVING after %.1f s (last: %s)\n", server.c_str(), timeout_s,
               last.c_str());
  return 1;
}
