// Error details built and parsed: the reason and its name, the domain, metadata and field
// violations, in a google.rpc.Status that any gRPC client decodes.
#include "densik/wire/error_reason.h"

#include <gtest/gtest.h>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace densik::wire {
namespace {

TEST(ErrorReason, NamesRoundTrip) {
  for (ErrorReason r :
       {ErrorReason::kInvalidField, ErrorReason::kLimitExceeded, ErrorReason::kMapNotFound,
        ErrorReason::kManipulatorNotFound, ErrorReason::kMapCacheFull, ErrorReason::kTooManyStreams,
        ErrorReason::kNotServing, ErrorReason::kDraining, ErrorReason::kDeadlineExceeded}) {
    EXPECT_EQ(ReasonFromName(ReasonName(r)), r) << ReasonName(r);
  }
  EXPECT_STREQ(ReasonName(ErrorReason::kMapNotFound), "MAP_NOT_FOUND");
  EXPECT_EQ(ReasonFromName("SOMETHING_NEW"), ErrorReason::kUnspecified);
}

TEST(ErrorReason, MakeErrorCarriesAGoogleRpcStatus) {
  const grpc::Status s = MakeError(grpc::StatusCode::NOT_FOUND, ErrorReason::kMapNotFound,
                                   "map_id: gone", {{"map_id", "abc"}});
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(s.error_message(), "map_id: gone");
  google::rpc::Status rpc;
  ASSERT_TRUE(rpc.ParseFromString(s.error_details()));
  EXPECT_EQ(rpc.code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_EQ(rpc.message(), "map_id: gone");
  ASSERT_EQ(rpc.details_size(), 1);
  google::rpc::ErrorInfo info;
  ASSERT_TRUE(rpc.details(0).UnpackTo(&info));
  EXPECT_EQ(info.reason(), "MAP_NOT_FOUND");
  EXPECT_EQ(info.domain(), "densik.v1");
  EXPECT_EQ(info.metadata().at("map_id"), "abc");
  EXPECT_EQ(ReasonOf(s), ErrorReason::kMapNotFound);
}

TEST(ErrorReason, FieldErrorNamesTheField) {
  const grpc::Status s =
      MakeFieldError(grpc::StatusCode::INVALID_ARGUMENT, ErrorReason::kInvalidField,
                     "targets[3].theta", "must be finite, got nan");
  EXPECT_EQ(s.error_message(), "targets[3].theta: must be finite, got nan");
  const ErrorDetails details = ParseErrorDetails(s);
  EXPECT_EQ(details.reason, ErrorReason::kInvalidField);
  EXPECT_EQ(details.field_violations,
            (std::vector<FieldViolation>{{"targets[3].theta", "must be finite, got nan"}}));
}

TEST(ErrorReason, OtherDomainsAndPlainStatusesHaveNoReason) {
  EXPECT_EQ(ReasonOf(grpc::Status(grpc::StatusCode::NOT_FOUND, "map_id: gone")),
            ErrorReason::kUnspecified);
  EXPECT_EQ(ReasonOf(grpc::Status(grpc::StatusCode::NOT_FOUND, "x", "not a proto \xff")),
            ErrorReason::kUnspecified);
  google::rpc::Status rpc;
  rpc.set_code(5);
  google::rpc::ErrorInfo info;
  info.set_reason("MAP_NOT_FOUND");
  info.set_domain("example.com");
  rpc.add_details()->PackFrom(info);
  EXPECT_EQ(ReasonOf(grpc::Status(grpc::StatusCode::NOT_FOUND, "x", rpc.SerializeAsString())),
            ErrorReason::kUnspecified);
}

}  // namespace
}  // namespace densik::wire
