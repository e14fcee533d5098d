// The full name of densik's gRPC service, as the health service and the channels' service
// config know it.
#pragma once

#include "densik/v1/inverse_kinematics.grpc.pb.h"

namespace densik::wire {

/// "densik.v1.InverseKinematics", from the generated service.
inline constexpr const char* kServiceName = v1::InverseKinematics::service_full_name();

}  // namespace densik::wire
