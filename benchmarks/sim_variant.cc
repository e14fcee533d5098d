#include "sim_variant.h"

#include <cstdint>
#include <sstream>
#include <stdexcept>

namespace densik::sim {

namespace {

// Whole positive number from text ("16"), or nothing.
std::optional<int64_t> ParseCount(const std::string& text) {
  if (text.empty() || text.size() > 12) return std::nullopt;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  const int64_t v = std::stoll(text);
  return v > 0 ? std::optional<int64_t>(v) : std::nullopt;
}

// The options of a search mode's name without its -FREE suffix, or nothing.
std::optional<SearchOptions> SearchModeOptions(const std::string& mode) {
  SearchOptions options;
  if (mode == "BALANCED") return PresetOptions(SearchPreset::kBalanced);
  if (mode == "EXACT") return PresetOptions(SearchPreset::kExact);
  if (mode == "EXACT-SERIAL") {  // exact without its helper thread
    options = PresetOptions(SearchPreset::kExact);
    options.helper_after = std::chrono::nanoseconds(0);
    return options;
  }
  if (mode.starts_with("BEAM") && ParseCount(mode.substr(4))) {
    options.mode = SearchMode::kBeam;
    options.beam_width = static_cast<int>(*ParseCount(mode.substr(4)));
    return options;
  }
  // DFS<n>: n expansions ordered by score; DFS<n>O<m>: the first m of them ordered.
  const size_t o = mode.find('O', 3);
  const std::optional<int64_t> budget =
      mode.starts_with("DFS") ? ParseCount(mode.substr(3, o == std::string::npos ? o : o - 3))
                              : std::nullopt;
  if (budget) {
    options.mode = SearchMode::kDepthFirst;
    options.node_budget = *budget;
    if (o == std::string::npos) return options;
    const std::optional<int64_t> ordered = ParseCount(mode.substr(o + 1));
    if (!ordered) return std::nullopt;
    options.ordered_nodes = *ordered;
    return options;
  }
  return std::nullopt;
}

}  // namespace

std::optional<Variant> ParseVariant(const std::string& name) {
  if (name == "NONE") return Variant{name, Avoidance::kNone, false, false, {}};
  if (name == "A") return Variant{name, Avoidance::kA, true, false, {}};
  if (name == "AB") return Variant{name, Avoidance::kAB, true, false, {}};
  if (name == "ABC") return Variant{name, Avoidance::kABC, true, false, {}};
  std::string mode = name;
  bool free_space = false;
  if (mode.size() > 5 && mode.ends_with("-FREE")) {
    free_space = true;
    mode.resize(mode.size() - 5);
  }
  const std::optional<SearchOptions> options = SearchModeOptions(mode);
  if (!options) return std::nullopt;
  return Variant{name, Avoidance::kABC, !free_space, true, *options};
}

std::vector<Variant> ParseVariantList(const std::string& list) {
  std::stringstream names(
      list == "all" ? "NONE,A,AB,ABC,BEAM16,BALANCED,EXACT,BALANCED-FREE,EXACT-FREE" : list);
  std::vector<Variant> variants;
  std::string name;
  while (std::getline(names, name, ',')) {
    const std::optional<Variant> v = ParseVariant(name);
    if (!v) {
      throw std::invalid_argument("unknown variant '" + name +
                                  "' (NONE, A, AB, ABC, BEAM<w>, DFS<n>[O<m>], BALANCED, EXACT, "
                                  "EXACT-SERIAL, <mode>-FREE or all)");
    }
    variants.push_back(*v);
  }
  return variants;
}

}  // namespace densik::sim
