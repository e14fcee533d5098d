#include "map_corpus.h"

#include <array>
#include <cmath>
#include <fstream>
#include <random>

#include "map_test_images.h"

namespace densik::test {
namespace {

namespace fs = std::filesystem;

const CorpusMap kCorpus[] = {
    {"nav2_turtlebot3_world.yaml", "100by50_10.pgm", CorpusImageKind::kPgmP5, 0.05, 0.0, 0.0, 0.0,
     true},
    {"nav2_testmap.yaml", "test/testmap.png", CorpusImageKind::kPngPalette, 0.1, 2.0, 3.0, 1.0,
     false},
    {"f1tenth_levine.yaml", "levine.png", CorpusImageKind::kPngGrey, 0.05, -51.224998, -51.224998,
     0.0, false},
    {"aws_small_house.yaml", "map.pgm", CorpusImageKind::kPgmP2, 0.05, -12.5, -12.5, 0.0, false},
    {"nav2_map_circular.yaml", "map_circular.pgm", CorpusImageKind::kPgmP5, 0.05, -10.0, -10.0, 0.0,
     false},
};

void WriteImage(const fs::path& path, const CorpusMap& map, const std::vector<uint8_t>& grey) {
  fs::create_directories(path.parent_path());
  std::vector<uint16_t> samples(grey.begin(), grey.end());
  if (map.negate) {
    for (uint16_t& v : samples) v = static_cast<uint16_t>(255 - v);
  }
  switch (map.kind) {
    case CorpusImageKind::kPgmP5:
    case CorpusImageKind::kPgmP2: {
      std::ofstream out(path, std::ios::binary);
      out << PgmBytes(map.kind == CorpusImageKind::kPgmP5 ? "P5" : "P2", kCorpusWidth,
                      kCorpusHeight, 255, samples);
      break;
    }
    case CorpusImageKind::kPngGrey:
      WritePng(path, PngSpec(kCorpusWidth, kCorpusHeight, PNG_COLOR_TYPE_GRAY, 8, samples));
      break;
    case CorpusImageKind::kPngPalette: {
      // Palette 0 black, 1 free grey, 2 unknown grey.
      std::vector<uint16_t> index(samples.size());
      for (size_t i = 0; i < samples.size(); ++i) {
        index[i] = samples[i] == 0 ? 0 : samples[i] == 254 ? 1 : 2;
      }
      PngSpec spec(kCorpusWidth, kCorpusHeight, PNG_COLOR_TYPE_PALETTE, 8, index);
      spec.palette = {{0, 0, 0}, {254, 254, 254}, {205, 205, 205}};
      WritePng(path, spec);
      break;
    }
  }
}

// Whether a world point lies inside an occupied or unknown pixel, from the pixels and the YAML's
// numbers alone.
bool PixelBlocked(const std::vector<uint8_t>& grey, const CorpusMap& map,
                  const Eigen::Vector2d& p) {
  const double dx = p.x() - map.origin_x, dy = p.y() - map.origin_y;
  const double c = std::cos(map.yaw), s = std::sin(map.yaw);
  const double u = (c * dx + s * dy) / map.resolution, v = (-s * dx + c * dy) / map.resolution;
  if (u < 0 || v < 0 || u >= kCorpusWidth || v >= kCorpusHeight) return false;
  // The collision rule counts cell interiors only: a point on a cell's edge touches it.
  if (std::abs(u - std::round(u)) < 1e-9 || std::abs(v - std::round(v)) < 1e-9) return false;
  const int column = static_cast<int>(u), row = kCorpusHeight - 1 - static_cast<int>(v);
  return grey[row * kCorpusWidth + column] != 254;
}

}  // namespace

std::span<const CorpusMap> MapCorpus() { return kCorpus; }

fs::path WriteCorpusMap(const fs::path& corpus_dir, const fs::path& dir, const CorpusMap& map,
                        const std::vector<uint8_t>& grey) {
  fs::create_directories(dir);
  fs::copy_file(corpus_dir / map.yaml, dir / map.yaml, fs::copy_options::overwrite_existing);
  WriteImage(dir / map.image, map, grey);
  return dir / map.yaml;
}

std::vector<uint8_t> RoomPixels(uint64_t seed) {
  std::vector<uint8_t> grey(kCorpusWidth * kCorpusHeight, 254);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> cx(20, kCorpusWidth - 20), cy(20, kCorpusHeight - 20),
      r(4, 14);
  std::vector<std::array<double, 3>> discs;
  for (int k = 0; k < 6; ++k) discs.push_back({cx(rng), cy(rng), r(rng)});
  for (int y = 0; y < kCorpusHeight; ++y) {
    for (int x = 0; x < kCorpusWidth; ++x) {
      uint8_t& v = grey[y * kCorpusWidth + x];
      if (x < 2 || y < 2 || x >= kCorpusWidth - 2 || y >= kCorpusHeight - 2) v = 0;
      for (const auto& [dx, dy, dr] : discs) {
        if ((x - dx) * (x - dx) + (y - dy) * (y - dy) < dr * dr) v = 0;
      }
      if (y >= 100 && y < 104 && x >= 150 && x < 200) v = 205;
    }
  }
  return grey;
}

bool SampledCollision(const Manipulator& arm, const std::vector<int>& states,
                      const std::vector<uint8_t>& grey, const CorpusMap& map) {
  const std::vector<Pose2> frames = arm.ForwardKinematics(states);
  Pose2 proximal = arm.base();
  for (int i = 0; i < arm.num_modules(); ++i) {
    const auto& body = arm.module(i).states[static_cast<size_t>(states[i])].body;
    for (size_t k = 0; k + 1 < body.size(); ++k) {
      const Eigen::Vector2d a = proximal * body[k], b = proximal * body[k + 1];
      const int steps = static_cast<int>((b - a).norm() / (map.resolution / 50)) + 1;
      for (int t = 0; t <= steps; ++t) {
        if (PixelBlocked(grey, map, a + (b - a) * (static_cast<double>(t) / steps))) return true;
      }
    }
    proximal = frames[static_cast<size_t>(i)];
  }
  return false;
}

}  // namespace densik::test
