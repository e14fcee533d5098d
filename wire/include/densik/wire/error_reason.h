// The machine-readable reasons of densik-server's errors, and the google.rpc.Status details
// that carry them (gRPC's richer error model): an ErrorInfo with the reason in domain
// "densik.v1", and for a bad field a BadRequest naming it. Programs act on the reason, never
// on the message, which stays for people. docs/API.md lists the reasons.
#pragma once

#include <grpcpp/support/status.h>

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace densik::wire {

/// The ErrorInfo domain of densik's reasons.
inline constexpr const char* kErrorDomain = "densik.v1";

enum class ErrorReason {
  kUnspecified,          ///< No densik reason in the details (or none at all).
  kInvalidField,         ///< INVALID_ARGUMENT: a request field is malformed.
  kLimitExceeded,        ///< RESOURCE_EXHAUSTED: a request field exceeds a server limit.
  kMapNotFound,          ///< NOT_FOUND: the server holds no map of that map_id.
  kManipulatorNotFound,  ///< NOT_FOUND: the server holds no manipulator of that name.
  kMapCacheFull,         ///< RESOURCE_EXHAUSTED: a map larger than the server's map cache.
  kTooManyStreams,       ///< RESOURCE_EXHAUSTED: the server's SolveStream limit is reached.
  kNotServing,           ///< UNAVAILABLE: the densities are not resident yet.
  kDraining,             ///< UNAVAILABLE: the server is shutting down.
  kDeadlineExceeded,     ///< DEADLINE_EXCEEDED: the call's deadline stopped the work.
};

/// The reason's name on the wire ("MAP_NOT_FOUND", ...); "REASON_UNSPECIFIED" for kUnspecified.
const char* ReasonName(ErrorReason reason);
/// The reason of a name; kUnspecified for a name this build does not know.
ErrorReason ReasonFromName(std::string_view name);

/// A field a request got wrong: its path ("targets[3].theta") and what is wrong with it.
struct FieldViolation {
  std::string field;
  std::string description;
  bool operator==(const FieldViolation&) const = default;
};

/// What the details of a status say.
struct ErrorDetails {
  ErrorReason reason = ErrorReason::kUnspecified;
  std::string reason_name;  ///< As sent, also when this build does not know it.
  std::string domain;
  std::map<std::string, std::string> metadata;
  std::vector<FieldViolation> field_violations;
};

/// A status with `message` and details carrying `reason` (and `metadata`).
grpc::Status MakeError(grpc::StatusCode code, ErrorReason reason, std::string message,
                       const std::map<std::string, std::string>& metadata = {});

/// A status for a bad field: the message "FIELD: DESCRIPTION", the details `reason` and a
/// BadRequest with the field's violation.
grpc::Status MakeFieldError(grpc::StatusCode code, ErrorReason reason, std::string_view field,
                            std::string_view description,
                            const std::map<std::string, std::string>& metadata = {});

/// The details of a status; an empty ErrorDetails (kUnspecified) when it carries none, or
/// none of densik's domain.
ErrorDetails ParseErrorDetails(const grpc::Status& status);

/// ParseErrorDetails(status).reason.
ErrorReason ReasonOf(const grpc::Status& status);

}  // namespace densik::wire
