// Reading a YAML tree strictly, with errors that name the file, the line and the key: the
// building blocks of the description file readers. Internal to densik_io.
#pragma once

#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>

#include "densik/io/file_error.h"
#include "densik/se2.h"

namespace densik::io::internal {

/// What every error needs: the file's name.
struct Context {
  std::string file;
};

/// Throws a FileError at `mark` (yaml-cpp's 0-based mark, written 1-based).
[[noreturn]] void Fail(const Context& context, const YAML::Mark& mark, const std::string& key,
                       const std::string& message);

/// The file's units: lengths are converted to metres, angles to radians.
struct Units {
  double unit_per_metre = 1.0;  ///< 1 for m, 100 for cm, 1000 for mm: metres = value / this.
  bool degrees = false;
};

/// The entries of a YAML map, read strictly: not a map, a duplicate key or a key outside
/// `allowed` is an error.
class Fields {
 public:
  Fields(const Context& context, const YAML::Node& map, std::string path,
         std::initializer_list<std::string_view> allowed);

  /// The value of `key`, or an invalid node when absent.
  YAML::Node Find(std::string_view key) const;
  bool Has(std::string_view key) const { return Find(key).IsDefined(); }
  /// The value of `key`; its absence is an error.
  YAML::Node Get(std::string_view key) const;
  /// The path of a key, e.g. "modules[2]" + "length".
  std::string Path(std::string_view key) const;
  const std::string& path() const { return path_; }
  const YAML::Mark& mark() const { return mark_; }

 private:
  const Context& context_;
  std::string path_;
  YAML::Mark mark_;
  std::vector<std::pair<std::string, YAML::Node>> entries_;
};

/// A number (integers or floats, YAML's .inf and .nan read as such and refused): finite.
double ReadNumber(const Context& context, const YAML::Node& node, const std::string& path);
/// A length, in metres: finite and >= 0 (> 0 when `positive`).
double ReadLength(const Context& context, const YAML::Node& node, const std::string& path,
                  const Units& units, bool positive);
/// A coordinate (any sign), in metres.
double ReadCoordinate(const Context& context, const YAML::Node& node, const std::string& path,
                      const Units& units);
/// An angle, in radians.
double ReadAngle(const Context& context, const YAML::Node& node, const std::string& path,
                 const Units& units);
/// An integer in [min, max].
int ReadInteger(const Context& context, const YAML::Node& node, const std::string& path, int min,
                int max);
/// A scalar's text.
std::string ReadString(const Context& context, const YAML::Node& node, const std::string& path);
/// The items of a sequence of at most `max_items`.
std::vector<YAML::Node> ReadSequence(const Context& context, const YAML::Node& node,
                                     const std::string& path, int max_items);
/// A pose or transform: {x, y, theta} (each defaulting to 0) or [x, y, theta].
Pose2 ReadPose(const Context& context, const YAML::Node& node, const std::string& path,
               const Units& units);
/// The keys x, y and theta of a map (each defaulting to 0) as a pose.
Pose2 ReadPoseFields(const Context& context, const Fields& fields, const Units& units);
/// A point [x, y].
Eigen::Vector2d ReadPoint(const Context& context, const YAML::Node& node, const std::string& path,
                          const Units& units);
/// A body polyline: a sequence of 1 .. max_points points.
std::vector<Eigen::Vector2d> ReadBody(const Context& context, const YAML::Node& node,
                                      const std::string& path, const Units& units, int max_points);

/// The path of item `index` of the sequence at `path`.
std::string ItemPath(const std::string& path, size_t index);

}  // namespace densik::io::internal
