#include "option_names.h"

namespace densik::tools {

Avoidance AvoidanceFromName(const std::string& name) {
  if (name == "NONE") return Avoidance::kNone;
  if (name == "A") return Avoidance::kA;
  if (name == "AB") return Avoidance::kAB;
  return Avoidance::kABC;
}

v1::SearchPreset SearchPresetFromName(const std::string& name) {
  if (name == "fast") return v1::SEARCH_PRESET_FAST;
  if (name == "balanced") return v1::SEARCH_PRESET_BALANCED;
  if (name == "exact") return v1::SEARCH_PRESET_EXACT;
  return v1::SEARCH_PRESET_UNSPECIFIED;
}

v1::SearchMode SearchModeFromName(const std::string& name) {
  if (name == "greedy") return v1::SEARCH_MODE_GREEDY;
  if (name == "depth-first") return v1::SEARCH_MODE_DEPTH_FIRST;
  if (name == "beam") return v1::SEARCH_MODE_BEAM;
  return v1::SEARCH_MODE_UNSPECIFIED;
}

}  // namespace densik::tools
