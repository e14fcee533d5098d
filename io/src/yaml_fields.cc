#include "yaml_fields.h"

#include <cmath>
#include <numbers>
#include <sstream>

namespace densik::io::internal {
namespace {

std::string List(std::initializer_list<std::string_view> names) {
  std::string out;
  for (std::string_view name : names) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

void RequireScalar(const Context& context, const YAML::Node& node, const std::string& path,
                   const char* what) {
  if (!node.IsScalar()) Fail(context, node.Mark(), path, std::string("expected ") + what);
}

}  // namespace

void Fail(const Context& context, const YAML::Mark& mark, const std::string& key,
          const std::string& message) {
  SourceLocation where{context.file, 0, 0};
  if (!mark.is_null()) {
    where.line = mark.line + 1;
    where.column = mark.column + 1;
  }
  throw FileError(where, key, message);
}

Fields::Fields(const Context& context, const YAML::Node& map, std::string path,
               std::initializer_list<std::string_view> allowed)
    : context_(context), path_(std::move(path)), mark_(map.Mark()) {
  if (!map.IsMap()) Fail(context, mark_, path_, "expected a map of keys");
  for (const auto& pair : map) {
    // Copies: the iterator's pairs are temporaries.
    const YAML::Node key_node = pair.first;
    const YAML::Node value = pair.second;
    const std::string key = key_node.IsScalar() ? key_node.Scalar() : "";
    const std::string key_path = Path(key);
    if (!key_node.IsScalar()) Fail(context, key_node.Mark(), path_, "a key must be a plain word");
    bool known = false;
    for (std::string_view a : allowed) known = known || a == key;
    if (!known) {
      Fail(context, key_node.Mark(), key_path,
           "unknown key (expected one of " + List(allowed) + ")");
    }
    if (Has(key)) Fail(context, key_node.Mark(), key_path, "duplicate key");
    entries_.emplace_back(key, value);
  }
}

YAML::Node Fields::Find(std::string_view key) const {
  for (const auto& [k, v] : entries_) {
    if (k == key) return v;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node Fields::Get(std::string_view key) const {
  YAML::Node value = Find(key);
  if (!value.IsDefined()) Fail(context_, mark_, Path(key), "missing key");
  return value;
}

std::string Fields::Path(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

std::string ItemPath(const std::string& path, size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

double ReadNumber(const Context& context, const YAML::Node& node, const std::string& path) {
  RequireScalar(context, node, path, "a number");
  double value = 0.0;
  if (!YAML::convert<double>::decode(node, value)) {
    Fail(context, node.Mark(), path, "expected a number, not '" + node.Scalar() + "'");
  }
  if (!std::isfinite(value)) Fail(context, node.Mark(), path, "not a finite number");
  return value;
}

double ReadLength(const Context& context, const YAML::Node& node, const std::string& path,
                  const Units& units, bool positive) {
  const double value = ReadNumber(context, node, path);
  if (value < 0.0 || (positive && value == 0.0)) {
    Fail(context, node.Mark(), path,
         std::string("a length must be ") + (positive ? "positive" : "non-negative"));
  }
  return value / units.unit_per_metre;
}

double ReadCoordinate(const Context& context, const YAML::Node& node, const std::string& path,
                      const Units& units) {
  return ReadNumber(context, node, path) / units.unit_per_metre;
}

double ReadAngle(const Context& context, const YAML::Node& node, const std::string& path,
                 const Units& units) {
  const double value = ReadNumber(context, node, path);
  // Multiplied before dividing, as the built-in arms write their degrees, so that equal
  // angles in degrees give equal radians to the last bit.
  return units.degrees ? value * std::numbers::pi / 180.0 : value;
}

int ReadInteger(const Context& context, const YAML::Node& node, const std::string& path, int min,
                int max) {
  RequireScalar(context, node, path, "an integer");
  long long value = 0;
  if (!YAML::convert<long long>::decode(node, value)) {
    Fail(context, node.Mark(), path, "expected an integer, not '" + node.Scalar() + "'");
  }
  if (value < min || value > max) {
    std::ostringstream range;
    range << "must be in [" << min << ", " << max << "], not " << value;
    Fail(context, node.Mark(), path, range.str());
  }
  return static_cast<int>(value);
}

std::string ReadString(const Context& context, const YAML::Node& node, const std::string& path) {
  RequireScalar(context, node, path, "a word");
  return node.Scalar();
}

std::vector<YAML::Node> ReadSequence(const Context& context, const YAML::Node& node,
                                     const std::string& path, int max_items) {
  if (!node.IsSequence()) Fail(context, node.Mark(), path, "expected a list");
  if (node.size() > static_cast<size_t>(max_items)) {
    Fail(context, node.Mark(), path,
         "more than " + std::to_string(max_items) + " items (" + std::to_string(node.size()) + ")");
  }
  std::vector<YAML::Node> items;
  for (const YAML::Node& item : node) items.push_back(item);
  return items;
}

Pose2 ReadPose(const Context& context, const YAML::Node& node, const std::string& path,
               const Units& units) {
  if (node.IsSequence()) {
    const std::vector<YAML::Node> xyt = ReadSequence(context, node, path, 3);
    if (xyt.size() != 3) Fail(context, node.Mark(), path, "expected [x, y, theta]");
    return Pose2(ReadCoordinate(context, xyt[0], ItemPath(path, 0), units),
                 ReadCoordinate(context, xyt[1], ItemPath(path, 1), units),
                 ReadAngle(context, xyt[2], ItemPath(path, 2), units));
  }
  return ReadPoseFields(context, Fields(context, node, path, {"x", "y", "theta"}), units);
}

Pose2 ReadPoseFields(const Context& context, const Fields& fields, const Units& units) {
  auto read = [&](std::string_view key, bool angle) {
    const YAML::Node value = fields.Find(key);
    if (!value.IsDefined()) return 0.0;
    return angle ? ReadAngle(context, value, fields.Path(key), units)
                 : ReadCoordinate(context, value, fields.Path(key), units);
  };
  return Pose2(read("x", false), read("y", false), read("theta", true));
}

Eigen::Vector2d ReadPoint(const Context& context, const YAML::Node& node, const std::string& path,
                          const Units& units) {
  const std::vector<YAML::Node> xy = ReadSequence(context, node, path, 2);
  if (xy.size() != 2) Fail(context, node.Mark(), path, "expected a point [x, y]");
  return {ReadCoordinate(context, xy[0], ItemPath(path, 0), units),
          ReadCoordinate(context, xy[1], ItemPath(path, 1), units)};
}

std::vector<Eigen::Vector2d> ReadBody(const Context& context, const YAML::Node& node,
                                      const std::string& path, const Units& units, int max_points) {
  const std::vector<YAML::Node> items = ReadSequence(context, node, path, max_points);
  if (items.empty()) Fail(context, node.Mark(), path, "a body needs at least one point");
  std::vector<Eigen::Vector2d> body;
  for (size_t i = 0; i < items.size(); ++i) {
    body.push_back(ReadPoint(context, items[i], ItemPath(path, i), units));
  }
  return body;
}

}  // namespace densik::io::internal
