// The core enums and their densik.v1 wire values, each mapped by one table for both
// directions, and the names of the wire-only enums.
#pragma once

#include <optional>

#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/transition.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// The wire value of `avoidance` (AVOIDANCE_UNSPECIFIED for a value outside the enum).
v1::Avoidance ToWire(Avoidance avoidance);
/// The core value of a wire one: AVOIDANCE_UNSPECIFIED means the default, ABC; nullopt for a
/// value this build does not know (a newer peer's, or any other number on the wire).
std::optional<Avoidance> FromWire(v1::Avoidance avoidance);

v1::SearchPreset ToWire(SearchPreset preset);
/// The core preset of a wire one; nullopt for SEARCH_PRESET_UNSPECIFIED (the server's default)
/// and for a value this build does not know (IsKnown tells them apart).
std::optional<SearchPreset> FromWire(v1::SearchPreset preset);

v1::SearchMode ToWire(SearchMode mode);
/// The core mode of a wire one; nullopt for SEARCH_MODE_UNSPECIFIED (the preset's) and for a
/// value this build does not know.
std::optional<SearchMode> FromWire(v1::SearchMode mode);

/// Whether a wire value is UNSPECIFIED or one this build maps.
bool IsKnown(v1::SearchPreset preset);
bool IsKnown(v1::SearchMode mode);

/// The wire value of a verdict (VERDICT_UNSPECIFIED for a value outside the enum).
v1::Verdict ToWire(Verdict verdict);

/// The wire value of a transition status.
v1::TransitionStatus ToWire(TransitionStatus status);

/// The name of a transition status ("SAFE", "NONE", "UNDECIDED"; "UNSPECIFIED" otherwise).
const char* TransitionStatusName(v1::TransitionStatus status);

/// The name of a verdict ("CONVERGED", "NOT_FOUND", "UNREACHABLE", "BLOCKED"; "UNSPECIFIED"
/// for any other value).
const char* VerdictName(v1::Verdict verdict);

/// The name of an outcome ("CONVERGED", "NOT_CONVERGED", "COLLISION", "UNREACHABLE";
/// "UNSPECIFIED" for any other value).
const char* OutcomeName(v1::Outcome outcome);

}  // namespace densik::wire
