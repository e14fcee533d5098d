// The core enums and their densik.v1 wire values, mapped in one place for the server, the
// client library and the tools (compiled into densik_proto, which all of them link).
#pragma once

#include <optional>

#include "densik/sectors.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// The wire value of `avoidance` (AVOIDANCE_UNSPECIFIED for a value outside the enum).
v1::Avoidance ToWire(Avoidance avoidance);

/// The core value of a wire one: AVOIDANCE_UNSPECIFIED means the default, ABC; nullopt for a
/// value this build does not know (a newer peer's, or any other number on the wire).
std::optional<Avoidance> FromWire(v1::Avoidance avoidance);

}  // namespace densik::wire
