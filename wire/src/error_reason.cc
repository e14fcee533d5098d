#include "densik/wire/error_reason.h"

#include <grpcpp/support/error_details.h>

#include <utility>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace densik::wire {

namespace {

const std::pair<ErrorReason, const char*> kReasonNames[] = {
    {ErrorReason::kUnspecified, "REASON_UNSPECIFIED"},
    {ErrorReason::kInvalidField, "INVALID_FIELD"},
    {ErrorReason::kLimitExceeded, "LIMIT_EXCEEDED"},
    {ErrorReason::kMapNotFound, "MAP_NOT_FOUND"},
    {ErrorReason::kManipulatorNotFound, "MANIPULATOR_NOT_FOUND"},
    {ErrorReason::kMapCacheFull, "MAP_CACHE_FULL"},
    {ErrorReason::kTooManyStreams, "TOO_MANY_STREAMS"},
    {ErrorReason::kNotServing, "NOT_SERVING"},
    {ErrorReason::kDraining, "DRAINING"},
    {ErrorReason::kDeadlineExceeded, "DEADLINE_EXCEEDED"},
};

google::rpc::Status RpcStatus(grpc::StatusCode code, ErrorReason reason, const std::string& message,
                              const std::map<std::string, std::string>& metadata) {
  google::rpc::Status status;
  status.set_code(static_cast<int32_t>(code));
  status.set_message(message);
  google::rpc::ErrorInfo info;
  info.set_reason(ReasonName(reason));
  info.set_domain(kErrorDomain);
  for (const auto& [key, value] : metadata) (*info.mutable_metadata())[key] = value;
  status.add_details()->PackFrom(info);
  return status;
}

grpc::Status WithDetails(const google::rpc::Status& details) {
  grpc::Status out;
  grpc::SetErrorDetails(details, &out);
  return out;
}

}  // namespace

const char* ReasonName(ErrorReason reason) {
  for (const auto& [r, name] : kReasonNames) {
    if (r == reason) return name;
  }
  return "REASON_UNSPECIFIED";
}

ErrorReason ReasonFromName(std::string_view name) {
  for (const auto& [reason, n] : kReasonNames) {
    if (name == n) return reason;
  }
  return ErrorReason::kUnspecified;
}

grpc::Status MakeError(grpc::StatusCode code, ErrorReason reason, std::string message,
                       const std::map<std::string, std::string>& metadata) {
  return WithDetails(RpcStatus(code, reason, message, metadata));
}

grpc::Status MakeFieldError(grpc::StatusCode code, ErrorReason reason, std::string_view field,
                            std::string_view description,
                            const std::map<std::string, std::string>& metadata) {
  const std::string message = std::string(field) + ": " + std::string(description);
  google::rpc::Status status = RpcStatus(code, reason, message, metadata);
  google::rpc::BadRequest bad_request;
  google::rpc::BadRequest::FieldViolation* violation = bad_request.add_field_violations();
  violation->set_field(std::string(field));
  violation->set_description(std::string(description));
  status.add_details()->PackFrom(bad_request);
  return WithDetails(status);
}

ErrorDetails ParseErrorDetails(const grpc::Status& status) {
  ErrorDetails out;
  google::rpc::Status details;
  if (status.error_details().empty() || !grpc::ExtractErrorDetails(status, &details).ok()) {
    return out;
  }
  for (const google::protobuf::Any& any : details.details()) {
    google::rpc::ErrorInfo info;
    google::rpc::BadRequest bad_request;
    if (any.Is<google::rpc::ErrorInfo>() && any.UnpackTo(&info) && info.domain() == kErrorDomain) {
      out.reason = ReasonFromName(info.reason());
      out.reason_name = info.reason();
      out.domain = info.domain();
      out.metadata.insert(info.metadata().begin(), info.metadata().end());
    } else if (any.Is<google::rpc::BadRequest>() && any.UnpackTo(&bad_request)) {
      for (const auto& v : bad_request.field_violations()) {
        out.field_violations.push_back({v.field(), v.description()});
      }
    }
  }
  return out;
}

ErrorReason ReasonOf(const grpc::Status& status) { return ParseErrorDetails(status).reason; }

}  // namespace densik::wire
