#include "densik/grpc_exit.h"

#include <grpc/grpc.h>

#include <thread>

namespace densik {

GrpcExitGuard::~GrpcExitGuard() {
  const auto until = std::chrono::steady_clock::now() + limit_;
  while (grpc_is_initialized() != 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  // grpc_init takes gRPC's initialization lock, which a detached clean-up holds while it runs,
  // and cancels one that has not started yet; grpc_shutdown_blocking then runs the whole
  // clean-up here, on this thread, before main returns.
  grpc_init();
  grpc_shutdown_blocking();
}

}  // namespace densik
