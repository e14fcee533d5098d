// The corpus of map_server YAML files written by other projects (tests/data/maps, sources in its
// README), with an image of the kind each names generated beside a copy of the YAML, and an
// independent collision check of an arm against the image's pixels. Shared by the io tests
// (loaded in-process) and the client tests (loaded with densik-cli put-map).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "densik/manipulator.h"

namespace densik::test {

enum class CorpusImageKind { kPgmP5, kPgmP2, kPngGrey, kPngPalette };

/// What a corpus YAML says, copied by hand from the file, and the image generated for it.
struct CorpusMap {
  const char* yaml;
  const char* image;  ///< As the YAML names it.
  CorpusImageKind kind;
  double resolution;
  double origin_x, origin_y, yaw;
  bool negate;
};

/// Every map of tests/data/maps.
std::span<const CorpusMap> MapCorpus();

/// The generated images' size in pixels.
inline constexpr int kCorpusWidth = 240, kCorpusHeight = 200;

/// A room: walls two pixels thick, a few discs and a band of unknown pixels, in map_saver's
/// values (0 occupied, 254 free, 205 unknown), rows from the top.
std::vector<uint8_t> RoomPixels(uint64_t seed);

/// Writes the YAML (copied verbatim from `corpus_dir`) and its image made from `grey` into
/// `dir`. @return the path of the copied YAML.
std::filesystem::path WriteCorpusMap(const std::filesystem::path& corpus_dir,
                                     const std::filesystem::path& dir, const CorpusMap& map,
                                     const std::vector<uint8_t>& grey);

/// Whether a configuration's bodies touch an occupied or unknown pixel, by fine point sampling
/// of every body against the pixels and the YAML's numbers alone.
bool SampledCollision(const Manipulator& arm, const std::vector<int>& states,
                      const std::vector<uint8_t>& grey, const CorpusMap& map);

}  // namespace densik::test
