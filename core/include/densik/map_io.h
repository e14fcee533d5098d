// Target lists and paths (CSV) and whole-file reads; map_server maps are read by densik_io
// (map_file.h).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "densik/se2.h"

namespace densik {

/// A file that cannot be read or does not follow its format. The message names the file
/// and what is wrong.
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Loads targets from CSV: a header line, then `x,y,theta` per line (theta in radians).
/// @throws FormatError on a missing file, a bad line or a non-finite value.
std::vector<Pose2> LoadTargetsCsv(const std::filesystem::path& path);

/// Loads target paths from CSV: a header line, then `path,step,x,y,theta` per line, the rows
/// of a path together with steps 0, 1, 2, ... in order. One list of waypoints per path, in the
/// file's order.
/// @throws FormatError on a missing file, a bad line, a non-finite value or a step out of order.
std::vector<std::vector<Pose2>> LoadPathsCsv(const std::filesystem::path& path);

/// Reads a whole file. @throws FormatError when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace densik
