#include "densik/wire/enums.h"

#include <utility>

namespace densik::wire {

namespace {

template <typename Core, typename Wire>
using EnumTable = std::initializer_list<std::pair<Core, Wire>>;

const EnumTable<Avoidance, v1::Avoidance> kAvoidances = {{Avoidance::kNone, v1::AVOIDANCE_NONE},
                                                         {Avoidance::kA, v1::AVOIDANCE_A},
                                                         {Avoidance::kAB, v1::AVOIDANCE_AB},
                                                         {Avoidance::kABC, v1::AVOIDANCE_ABC}};
const EnumTable<SearchPreset, v1::SearchPreset> kPresets = {
    {SearchPreset::kFast, v1::SEARCH_PRESET_FAST},
    {SearchPreset::kBalanced, v1::SEARCH_PRESET_BALANCED},
    {SearchPreset::kExact, v1::SEARCH_PRESET_EXACT}};
const EnumTable<SearchMode, v1::SearchMode> kModes = {
    {SearchMode::kGreedy, v1::SEARCH_MODE_GREEDY},
    {SearchMode::kDepthFirst, v1::SEARCH_MODE_DEPTH_FIRST},
    {SearchMode::kBeam, v1::SEARCH_MODE_BEAM}};
const EnumTable<Verdict, v1::Verdict> kVerdicts = {{Verdict::kConverged, v1::VERDICT_CONVERGED},
                                                   {Verdict::kNotFound, v1::VERDICT_NOT_FOUND},
                                                   {Verdict::kUnreachable, v1::VERDICT_UNREACHABLE},
                                                   {Verdict::kBlocked, v1::VERDICT_BLOCKED}};
const EnumTable<TransitionStatus, v1::TransitionStatus> kTransitionStatuses = {
    {TransitionStatus::kSafe, v1::TRANSITION_SAFE},
    {TransitionStatus::kNone, v1::TRANSITION_NONE},
    {TransitionStatus::kUndecided, v1::TRANSITION_UNDECIDED}};
const EnumTable<v1::TransitionStatus, const char*> kTransitionStatusNames = {
    {v1::TRANSITION_SAFE, "SAFE"},
    {v1::TRANSITION_NONE, "NONE"},
    {v1::TRANSITION_UNDECIDED, "UNDECIDED"}};
const EnumTable<v1::Verdict, const char*> kVerdictNames = {{v1::VERDICT_CONVERGED, "CONVERGED"},
                                                           {v1::VERDICT_NOT_FOUND, "NOT_FOUND"},
                                                           {v1::VERDICT_UNREACHABLE, "UNREACHABLE"},
                                                           {v1::VERDICT_BLOCKED, "BLOCKED"}};
const EnumTable<v1::Outcome, const char*> kOutcomeNames = {
    {v1::OUTCOME_CONVERGED, "CONVERGED"},
    {v1::OUTCOME_NOT_CONVERGED, "NOT_CONVERGED"},
    {v1::OUTCOME_COLLISION, "COLLISION"},
    {v1::OUTCOME_UNREACHABLE, "UNREACHABLE"}};

template <typename Core, typename Wire>
Wire WireOf(const EnumTable<Core, Wire>& table, Core value, Wire otherwise) {
  for (const auto& [core, wire] : table) {
    if (core == value) return wire;
  }
  return otherwise;
}

template <typename Core, typename Wire>
std::optional<Core> CoreOf(const EnumTable<Core, Wire>& table, Wire value) {
  for (const auto& [core, wire] : table) {
    if (wire == value) return core;
  }
  return std::nullopt;
}

}  // namespace

v1::Avoidance ToWire(Avoidance avoidance) {
  return WireOf(kAvoidances, avoidance, v1::AVOIDANCE_UNSPECIFIED);
}

std::optional<Avoidance> FromWire(v1::Avoidance avoidance) {
  if (avoidance == v1::AVOIDANCE_UNSPECIFIED) return Avoidance::kABC;
  return CoreOf(kAvoidances, avoidance);
}

v1::SearchPreset ToWire(SearchPreset preset) {
  return WireOf(kPresets, preset, v1::SEARCH_PRESET_UNSPECIFIED);
}

std::optional<SearchPreset> FromWire(v1::SearchPreset preset) { return CoreOf(kPresets, preset); }

v1::SearchMode ToWire(SearchMode mode) { return WireOf(kModes, mode, v1::SEARCH_MODE_UNSPECIFIED); }

std::optional<SearchMode> FromWire(v1::SearchMode mode) { return CoreOf(kModes, mode); }

bool IsKnown(v1::SearchPreset preset) {
  return preset == v1::SEARCH_PRESET_UNSPECIFIED || FromWire(preset).has_value();
}

bool IsKnown(v1::SearchMode mode) {
  return mode == v1::SEARCH_MODE_UNSPECIFIED || FromWire(mode).has_value();
}

v1::Verdict ToWire(Verdict verdict) { return WireOf(kVerdicts, verdict, v1::VERDICT_UNSPECIFIED); }

v1::TransitionStatus ToWire(TransitionStatus status) {
  return WireOf(kTransitionStatuses, status, v1::TRANSITION_STATUS_UNSPECIFIED);
}

const char* TransitionStatusName(v1::TransitionStatus status) {
  return WireOf(kTransitionStatusNames, status, static_cast<const char*>("UNSPECIFIED"));
}

const char* VerdictName(v1::Verdict verdict) {
  return WireOf(kVerdictNames, verdict, static_cast<const char*>("UNSPECIFIED"));
}

const char* OutcomeName(v1::Outcome outcome) {
  return WireOf(kOutcomeNames, outcome, static_cast<const char*>("UNSPECIFIED"));
}

}  // namespace densik::wire
