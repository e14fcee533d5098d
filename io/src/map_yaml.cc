// The YAML half of a map_server map, with Nav2 map_io's keys; unknown keys are ignored.
#include <cmath>

#include "densik/io/map_file.h"
#include "yaml_fields.h"

namespace densik::io {
namespace {

using internal::Context;
using internal::Fail;

YAML::Node Required(const Context& context, const YAML::Node& root, const char* key) {
  const YAML::Node value = root[key];
  if (!value.IsDefined()) Fail(context, root.Mark(), key, "missing key");
  return value;
}

// negate: an integer (non-zero is true, as map_io reads it) or a YAML boolean.
bool ReadNegate(const Context& context, const YAML::Node& node) {
  if (node.IsScalar()) {
    long long number = 0;
    if (YAML::convert<long long>::decode(node, number)) return number != 0;
    bool flag = false;
    if (YAML::convert<bool>::decode(node, flag)) return flag;
  }
  Fail(context, node.Mark(), "negate", "expected 0, 1, true or false");
}

MapMode ReadMode(const Context& context, const YAML::Node& node) {
  const std::string mode = internal::ReadString(context, node, "mode");
  if (mode == "trinary") return MapMode::kTrinary;
  if (mode == "scale") return MapMode::kScale;
  if (mode == "raw") return MapMode::kRaw;
  Fail(context, node.Mark(), "mode", "'" + mode + "' is not trinary, scale or raw");
}

void ReadOrigin(const Context& context, const YAML::Node& node, MapYaml& yaml) {
  const std::vector<YAML::Node> items = internal::ReadSequence(context, node, "origin", 3);
  if (items.size() != 3) Fail(context, node.Mark(), "origin", "expected [x, y, yaw]");
  yaml.origin = {internal::ReadNumber(context, items[0], "origin[0]"),
                 internal::ReadNumber(context, items[1], "origin[1]")};
  yaml.yaw = internal::ReadNumber(context, items[2], "origin[2]");
}

double ReadThreshold(const Context& context, const YAML::Node& root, const char* key,
                     double fallback) {
  const YAML::Node node = root[key];
  if (!node.IsDefined()) return fallback;
  const double value = internal::ReadNumber(context, node, key);
  if (value < 0.0 || value > 1.0) Fail(context, node.Mark(), key, "must be in [0, 1]");
  return value;
}

}  // namespace

MapYaml ParseMapYaml(std::string_view text, const std::filesystem::path& yaml_path) {
  const Context context{yaml_path.string()};
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    Fail(context, e.mark, "", "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) Fail(context, root.Mark(), "", "expected a map of keys");
  MapYaml yaml;
  const YAML::Node image = Required(context, root, "image");
  const std::string name = internal::ReadString(context, image, "image");
  if (name.empty()) Fail(context, image.Mark(), "image", "empty file name");
  yaml.image = name;
  if (yaml.image.is_relative()) yaml.image = yaml_path.parent_path() / yaml.image;

  const YAML::Node resolution = Required(context, root, "resolution");
  yaml.resolution = internal::ReadNumber(context, resolution, "resolution");
  if (!(yaml.resolution > 0.0)) Fail(context, resolution.Mark(), "resolution", "must be positive");
  ReadOrigin(context, Required(context, root, "origin"), yaml);

  if (root["negate"].IsDefined()) yaml.negate = ReadNegate(context, root["negate"]);
  if (root["mode"].IsDefined()) yaml.mode = ReadMode(context, root["mode"]);
  yaml.occupied_thresh = ReadThreshold(context, root, "occupied_thresh", yaml.occupied_thresh);
  yaml.free_thresh = ReadThreshold(context, root, "free_thresh", yaml.free_thresh);
  if (yaml.free_thresh > yaml.occupied_thresh) {
    Fail(context, root["free_thresh"].Mark(), "free_thresh", "must not be above occupied_thresh");
  }
  return yaml;
}

}  // namespace densik::io
