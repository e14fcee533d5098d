#include "densik/wire/option_names.h"

#include <utility>

namespace densik::wire {

namespace {

template <typename Value>
using NameTable = std::initializer_list<std::pair<const char*, Value>>;

const NameTable<Avoidance> kAvoidances = {{"NONE", Avoidance::kNone},
                                          {"A", Avoidance::kA},
                                          {"AB", Avoidance::kAB},
                                          {"ABC", Avoidance::kABC}};
const NameTable<v1::SearchPreset> kPresets = {{"fast", v1::SEARCH_PRESET_FAST},
                                              {"balanced", v1::SEARCH_PRESET_BALANCED},
                                              {"exact", v1::SEARCH_PRESET_EXACT}};
const NameTable<v1::SearchMode> kModes = {{"greedy", v1::SEARCH_MODE_GREEDY},
                                          {"depth-first", v1::SEARCH_MODE_DEPTH_FIRST},
                                          {"beam", v1::SEARCH_MODE_BEAM}};

template <typename Value>
Value FromName(const NameTable<Value>& table, const std::string& name, Value otherwise) {
  for (const auto& [n, value] : table) {
    if (name == n) return value;
  }
  return otherwise;
}

template <typename Value>
std::vector<std::string> Names(const NameTable<Value>& table) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.emplace_back(entry.first);
  return names;
}

}  // namespace

Avoidance AvoidanceFromName(const std::string& name) {
  return FromName(kAvoidances, name, Avoidance::kABC);
}

v1::SearchPreset SearchPresetFromName(const std::string& name) {
  return FromName(kPresets, name, v1::SEARCH_PRESET_UNSPECIFIED);
}

v1::SearchMode SearchModeFromName(const std::string& name) {
  return FromName(kModes, name, v1::SEARCH_MODE_UNSPECIFIED);
}

std::vector<std::string> AvoidanceNames() { return Names(kAvoidances); }
std::vector<std::string> SearchPresetNames() { return Names(kPresets); }
std::vector<std::string> SearchModeNames() { return Names(kModes); }

}  // namespace densik::wire
