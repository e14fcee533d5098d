#pragma once

#include <chrono>

namespace densik {

// Lets a short-lived program exit only after gRPC has finished its clean-up.
//
// gRPC releases its last library reference asynchronously: when a channel's callback queue
// is deleted on one of gRPC's own threads, the clean-up runs on a detached thread. A program
// that returns from main meanwhile cuts that thread off mid-way, and LeakSanitizer reports what
// it still held (for instance the OpenSSL state of a failing TLS handshake). Declare one of
// these first in main: its destructor runs after every channel, stub and call of main is gone,
// waits (at most `limit`) until gRPC holds no reference, then completes the clean-up on the
// calling thread.
class GrpcExitGuard {
 public:
  explicit GrpcExitGuard(std::chrono::milliseconds limit = std::chrono::milliseconds(2000))
      : limit_(limit) {}
  GrpcExitGuard(const GrpcExitGuard&) = delete;
  GrpcExitGuard& operator=(const GrpcExitGuard&) = delete;
  ~GrpcExitGuard();

 private:
  std::chrono::milliseconds limit_;
};

}  // namespace densik
