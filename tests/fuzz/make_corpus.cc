// Writes the seed corpus of every fuzz target: densik-fuzz-corpus <tests/fuzz/corpus>.
// Valid requests and files, and near-valid ones that each break one rule, so that the fuzzer
// starts on both sides of every check. Deterministic: the same build writes the same bytes.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_digest.h"
#include "densik/map_io.h"
#include "densik/wire/geometry.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"
#include "density_cache.h"
#include "fuzz_support.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = densik::v1;
using densik::wire::ToWire;

fs::path root;

void Write(const std::string& target, const std::string& name, const std::string& bytes) {
  const fs::path dir = root / target;
  fs::create_directories(dir);
  std::ofstream out(dir / name, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + (dir / name).string());
}

void SetPose(v1::Pose2D* p, double x, double y, double theta) {
  p->set_x(x);
  p->set_y(y);
  p->set_theta(theta);
}

// A 24 x 16 grid at 0.25 with a block in front of the base.
densik::OccupancyGrid SmallGrid() {
  std::vector<uint8_t> cells(24 * 16, 0);
  for (int iy = 6; iy < 10; ++iy) {
    for (int ix = 14; ix < 17; ++ix) cells[static_cast<size_t>(iy) * 24 + ix] = 1;
  }
  return densik::OccupancyGrid(Eigen::Vector2d(-1.0, -2.0), 0.25, 24, 16, std::move(cells));
}

void SolveSeeds() {
  const std::string t = "solve";
  v1::SolveRequest r;
  SetPose(r.mutable_target(), 2.5, 1.0, 0.3);
  Write(t, "free_space", r.SerializeAsString());
  v1::SolveRequest six = r;
  six.set_manipulator("paper-6");
  six.mutable_options()->set_tolerance(0.05);
  Write(t, "paper6_tolerance", six.SerializeAsString());
  v1::SolveRequest grid = r;
  *grid.mutable_grid() = ToWire(SmallGrid());
  for (v1::Avoidance a :
       {v1::AVOIDANCE_NONE, v1::AVOIDANCE_A, v1::AVOIDANCE_AB, v1::AVOIDANCE_ABC}) {
    grid.mutable_options()->set_avoidance(a);
    Write(t, "grid_" + v1::Avoidance_Name(a), grid.SerializeAsString());
  }
  grid.mutable_options()->set_outside_occupied(true);
  Write(t, "grid_outside_occupied", grid.SerializeAsString());
  v1::SolveRequest by_id = r;
  by_id.set_map_id(densik::GridDigestHex(densik::fuzz::KnownGrid(false)));
  Write(t, "known_map_id", by_id.SerializeAsString());
  by_id.mutable_options()->set_outside_occupied(true);
  Write(t, "known_map_id_outside_occupied", by_id.SerializeAsString());
  // Near-valid: each breaks one rule.
  v1::SolveRequest bad = r;
  bad.mutable_target()->set_theta(std::numeric_limits<double>::quiet_NaN());
  Write(t, "bad_nan_theta", bad.SerializeAsString());
  bad = r;
  bad.set_manipulator("paper-5");
  Write(t, "bad_unknown_manipulator", bad.SerializeAsString());
  bad = r;
  bad.set_map_id(std::string(64, 'A'));
  Write(t, "bad_map_id_uppercase", bad.SerializeAsString());
  bad = r;
  bad.set_map_id(std::string(64, '0'));
  Write(t, "bad_map_id_unknown", bad.SerializeAsString());
  bad = grid;
  bad.mutable_grid()->set_width(25);
  Write(t, "bad_cells_size", bad.SerializeAsString());
  bad = grid;
  bad.mutable_grid()->set_resolution(1e-4);
  Write(t, "bad_padded_over_limit", bad.SerializeAsString());
  bad = grid;
  bad.mutable_grid()->set_width(100000);
  bad.mutable_grid()->set_height(100000);
  Write(t, "bad_cells_over_limit", bad.SerializeAsString());
  bad = r;
  bad.mutable_options()->set_tolerance(-1.0);
  Write(t, "bad_tolerance", bad.SerializeAsString());
  bad = r;
  bad.mutable_options()->set_search_mode(static_cast<v1::SearchMode>(7));
  Write(t, "bad_search_mode", bad.SerializeAsString());
  bad.Clear();
  Write(t, "bad_no_target", bad.SerializeAsString());
}

void BatchSeeds() {
  const std::string t = "solve_batch";
  v1::SolveBatchRequest r;
  for (int k = 0; k < 6; ++k) SetPose(r.add_targets(), 0.5 * k - 1.0, 1.5 - 0.4 * k, 0.2 * k);
  Write(t, "free_space", r.SerializeAsString());
  v1::SolveBatchRequest grid = r;
  *grid.mutable_grid() = ToWire(SmallGrid());
  grid.set_manipulator("paper-6");
  grid.mutable_options()->set_avoidance(v1::AVOIDANCE_AB);
  Write(t, "grid_paper6", grid.SerializeAsString());
  v1::SolveBatchRequest full = r;
  while (full.targets_size() < 64) SetPose(full.add_targets(), 0.05 * full.targets_size(), 1.0, 0);
  Write(t, "full_batch", full.SerializeAsString());
  v1::SolveBatchRequest bad = full;
  SetPose(bad.add_targets(), 1, 1, 1);
  Write(t, "bad_over_batch_limit", bad.SerializeAsString());
  bad = r;
  bad.mutable_targets(3)->set_x(std::numeric_limits<double>::infinity());
  Write(t, "bad_inf_target", bad.SerializeAsString());
  bad.Clear();
  Write(t, "bad_empty", bad.SerializeAsString());
  bad = r;
  bad.set_map_id(densik::GridDigestHex(SmallGrid()));
  Write(t, "bad_map_id_not_registered", bad.SerializeAsString());
}

void PathSeeds() {
  const std::string t = "solve_path";
  v1::SolvePathRequest r;
  r.set_manipulator("paper-6");
  for (int k = 0; k < 8; ++k) SetPose(r.add_waypoints(), 3.0 + 0.1 * k, 1.0 + 0.05 * k, 0.3);
  for (int k = 0; k < 6; ++k) r.add_current_states(2);
  Write(t, "free_space", r.SerializeAsString());
  v1::SolvePathRequest grid = r;
  *grid.mutable_grid() = ToWire(SmallGrid());
  grid.mutable_options()->set_preset(v1::SEARCH_PRESET_BALANCED);
  grid.mutable_options()->set_plan_transition(true);
  grid.set_candidates(3);
  Write(t, "grid_transitions", grid.SerializeAsString());
  v1::SolvePathRequest bad = r;
  bad.clear_current_states();
  Write(t, "bad_no_start", bad.SerializeAsString());
  bad = r;
  bad.set_candidates(0);
  Write(t, "bad_candidates", bad.SerializeAsString());
  bad = r;
  bad.add_current_states(7);
  Write(t, "bad_start_length", bad.SerializeAsString());
  bad = r;
  while (bad.waypoints_size() <= 64) SetPose(bad.add_waypoints(), 1, 1, 1);
  Write(t, "bad_over_batch_limit", bad.SerializeAsString());
}

void PutSeeds() {
  const std::string t = "put_obstacle_map";
  v1::PutObstacleMapRequest r;
  *r.mutable_grid() = ToWire(SmallGrid());
  Write(t, "small_grid", r.SerializeAsString());
  *r.mutable_grid() = ToWire(densik::fuzz::KnownGrid(false));
  Write(t, "known_grid", r.SerializeAsString());
  *r.mutable_grid() = ToWire(densik::OccupancyGrid(Eigen::Vector2d(3, 3), 1.0, 0, 0, {}));
  Write(t, "empty_grid", r.SerializeAsString());
  v1::PutObstacleMapRequest bad;
  Write(t, "bad_no_grid", bad.SerializeAsString());
  bad = r;
  *bad.mutable_grid() = ToWire(SmallGrid());
  bad.mutable_grid()->mutable_origin()->set_x(1e308);
  bad.mutable_grid()->set_resolution(1e306);
  Write(t, "bad_far_corner", bad.SerializeAsString());
  bad.mutable_grid()->set_resolution(0.0);
  Write(t, "bad_zero_resolution", bad.SerializeAsString());
}

void MapIoSeeds() {
  const std::string t = "map_io";
  const std::string yaml = densik::ReadFile(fs::path(DENSIK_BENCH_DATA_DIR) / "map_1000.yaml");
  // A 40 x 30 crop of the benchmark map's image (its top-left corner), as P5 and as P2.
  const densik::io::MapImage full = densik::io::DecodeMapImage(
      densik::ReadFile(fs::path(DENSIK_BENCH_DATA_DIR) / "map_1000.pgm"), "map_1000.pgm");
  const int w = 40, h = 30;
  std::string p5 =
      "P5\n# crop of map_1000\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  std::string p2 = "P2\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  std::string p5_16 = "P5 " + std::to_string(w) + " " + std::to_string(h) + " 1000\n";
  for (int row = 0; row < h; ++row) {
    for (int col = 0; col < w; ++col) {
      const uint16_t v = full.samples[static_cast<size_t>(row) * full.width + col * 4];
      p5.push_back(static_cast<char>(v));
      p2 += std::to_string(v) + (col + 1 == w ? "\n" : " ");
      const uint16_t v16 = static_cast<uint16_t>(v * 1000 / 255);
      p5_16.push_back(static_cast<char>(v16 >> 8));
      p5_16.push_back(static_cast<char>(v16 & 0xff));
    }
  }
  const std::string nul(1, '\0');
  Write(t, "bench_yaml_p5", yaml + nul + p5);
  Write(t, "bench_yaml_p2", yaml + nul + p2);
  Write(t, "yaml_p5_16bit",
        "image: \"m.pgm\"  # quoted\nresolution: 0.05\norigin: [ 1.5, -2, 0 ]\nnegate: 1\n"
        "mode: trinary\noccupied_thresh: 0.9\nfree_thresh: 0.1\n" +
            nul + p5_16);
  Write(t, "yaml_tiny_p2",
        "---\nimage: a.pgm\nresolution: 1\norigin: [0,0,0]\n" + nul + "P2 3 2 9\n0 9 4\n9 0 5\n");
  Write(t, "yaml_yaw", "image: a.pgm\nresolution: 1\norigin: [0,0,0.5]\n" + nul + "P2 1 1 1 0\n");
  Write(t, "bad_pgm_truncated", yaml + nul + p5.substr(0, p5.size() / 2));
  Write(t, "bad_pgm_huge_header", yaml + nul + "P5 67108864 67108864 255\n\x01");
  Write(t, "bad_thresholds",
        "image: a.pgm\nresolution: 0.1\norigin: [0,0,0]\nfree_thresh: 0.7\n" + nul +
            "P2 2 1 255 0 255");
}

void CacheSeeds() {
  const std::string t = "density_cache";
  const densik::Manipulator arm = densik::fuzz::CacheManipulator();
  const densik::SectionDensities densities = densik::SectionDensities::Build(arm);
  const fs::path dir = fs::temp_directory_path() / "densik-fuzz-corpus-cache";
  densik::server::StoreDensityCache(dir, arm, densities);
  const std::string file = densik::ReadFile(densik::server::DensityCachePath(dir, arm));
  fs::remove_all(dir);
  constexpr size_t kHeader = 96;
  Write(t, "valid_file", std::string(1, '\0') + file);
  Write(t, "valid_payload", std::string(1, '\1') + file.substr(kHeader));
  Write(t, "payload_count_2", std::string(1, '\3') + std::string(1, '\2') + file.substr(kHeader));
  Write(t, "truncated_file", std::string(1, '\0') + file.substr(0, file.size() - 7));
  std::string flipped = file;
  flipped[kHeader + 40] ^= 0x10;
  Write(t, "checksum_mismatch", std::string(1, '\0') + flipped);
  Write(t, "payload_flipped", std::string(1, '\1') + flipped.substr(kHeader));
  Write(t, "header_only", std::string(1, '\0') + file.substr(0, kHeader));
}

void ManipulatorFileSeeds() {
  const std::string t = "manipulator_file";
  for (const auto& entry : fs::directory_iterator(DENSIK_EXAMPLES_DIR)) {
    if (entry.path().extension() != ".yaml") continue;
    Write(t, "example_" + entry.path().stem().string(), densik::ReadFile(entry.path()));
  }
  Write(t, "bad_unknown_kind", "name: a\nmodules:\n  - kind: wheel\n    length: 1\n");
  Write(t, "bad_repeat_zero",
        "name: a\nmodules:\n  - kind: revolute\n    length: 1\n    angles: [0]\n"
        "    repeat: 0\n");
  Write(t, "bad_alias_bodies",
        "name: a\nmodules:\n  - kind: custom\n    states:\n      - {x: 1, y: 0, theta: 0, "
        "body: &b [[0, 0], [1, 0]]}\n      - {x: 1, y: 0, theta: 0.1, body: *b}\n"
        "    repeat: 100000\n");
  Write(t, "huge_lengths",
        "name: a\nmodules:\n  - kind: revolute\n    length: 1e308\n    angles: [0, 1]\n"
        "    repeat: 3\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: densik-fuzz-corpus <corpus folder>\n");
    return 2;
  }
  root = argv[1];
  SolveSeeds();
  BatchSeeds();
  PathSeeds();
  PutSeeds();
  MapIoSeeds();
  CacheSeeds();
  ManipulatorFileSeeds();
  std::printf("wrote the seed corpus under %s\n", root.c_str());
  return 0;
}
