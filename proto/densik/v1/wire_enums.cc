#include "densik/v1/wire_enums.h"

namespace densik::wire {

v1::Avoidance ToWire(Avoidance avoidance) {
  switch (avoidance) {
    case Avoidance::kNone:
      return v1::AVOIDANCE_NONE;
    case Avoidance::kA:
      return v1::AVOIDANCE_A;
    case Avoidance::kAB:
      return v1::AVOIDANCE_AB;
    case Avoidance::kABC:
      return v1::AVOIDANCE_ABC;
  }
  return v1::AVOIDANCE_UNSPECIFIED;
}

std::optional<Avoidance> FromWire(v1::Avoidance avoidance) {
  switch (avoidance) {
    case v1::AVOIDANCE_UNSPECIFIED:
    case v1::AVOIDANCE_ABC:
      return Avoidance::kABC;
    case v1::AVOIDANCE_NONE:
      return Avoidance::kNone;
    case v1::AVOIDANCE_A:
      return Avoidance::kA;
    case v1::AVOIDANCE_AB:
      return Avoidance::kAB;
    default:
      return std::nullopt;
  }
}

}  // namespace densik::wire
