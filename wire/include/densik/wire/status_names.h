// The names of gRPC status codes, as logs, metrics labels and the tools' JSON print them.
#pragma once

#include <grpcpp/support/status.h>

#include <string>

namespace densik::wire {

/// "OK", "INVALID_ARGUMENT", ... (absl's names, which are gRPC's); "UNKNOWN" for a number
/// outside the enum.
std::string StatusCodeName(grpc::StatusCode code);

}  // namespace densik::wire
