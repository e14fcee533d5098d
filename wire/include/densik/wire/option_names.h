// The names the tools' flags take for the solve settings (--avoidance, --preset, --mode),
// shared by densik-cli, densik-loadtest and the bench client: one table per enum gives both
// directions. CLI11 checks a flag against the names first.
#pragma once

#include <string>
#include <vector>

#include "densik/sectors.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// NONE, A, AB or ABC; any other name is ABC, the default.
Avoidance AvoidanceFromName(const std::string& name);
/// fast, balanced or exact; any other name (the empty one: the server's default) is
/// SEARCH_PRESET_UNSPECIFIED.
v1::SearchPreset SearchPresetFromName(const std::string& name);
/// greedy, depth-first or beam; any other name (the empty one: the preset's) is
/// SEARCH_MODE_UNSPECIFIED.
v1::SearchMode SearchModeFromName(const std::string& name);

/// The names each of the functions above maps, in the order of their values (for the flags'
/// CLI::IsMember checks and their help).
std::vector<std::string> AvoidanceNames();
std::vector<std::string> SearchPresetNames();
std::vector<std::string> SearchModeNames();

}  // namespace densik::wire
