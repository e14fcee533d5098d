// Manipulator description files (YAML; schema in docs/MANIPULATORS.md): an arm of any module
// kinds, in physical units, with its base and its density grid and tolerance.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "densik/arm_model.h"
#include "densik/io/file_error.h"

namespace densik::io {

/// Bounds on what a file may ask for, so that a file cannot make its reader allocate without
/// limit.
struct ManipulatorFileLimits {
  /// Estimated memory of the density functions (EstimateDensityMemoryBytes), in bytes.
  size_t max_density_bytes = size_t{1} << 30;
  int max_modules = 1024;      ///< After `repeat`.
  int max_states = 1024;       ///< Per module.
  int max_body_points = 4096;  ///< Per body.
  /// Body points of all modules together, after `repeat`: YAML aliases let a small file
  /// repeat one large body in every state.
  size_t max_total_body_points = size_t{1} << 20;
};

/// A manipulator read from a file.
struct ManipulatorFile {
  ArmModel arm;  ///< Lengths in metres (length_unit "m"), angles in radians.
  /// Where the file gives the arm's name (for errors about names across files).
  SourceLocation name_location;
  /// Per module, base first, the name its entry gave ("NAME", or "NAME[k]" for the k-th of a
  /// repeated entry, k from 0); empty for unnamed entries.
  std::vector<std::string> module_names;
};

/// Reads a manipulator description file. The whole file is read and checked before the
/// manipulator is made: a bad file yields nothing but the error.
/// @throws FileError naming the file, the line, the column and the key: a missing file,
///         malformed YAML, an unknown or duplicate key, an unknown kind, a module without
///         states, a non-finite or negative length, repeat < 1, duplicate module names, a body
///         without points, a limit passed (among them the density memory).
ManipulatorFile ReadManipulatorFile(const std::filesystem::path& path,
                                    const ManipulatorFileLimits& limits = {});

/// As ReadManipulatorFile, from the file's text; `file_name` is what errors name.
ManipulatorFile ParseManipulatorFile(std::string_view text, const std::string& file_name,
                                     const ManipulatorFileLimits& limits = {});

/// Checks that no two files name their arms alike (a service holds arms by name).
/// @throws FileError at the later file's name, naming the earlier file too.
void CheckDistinctNames(std::span<const ManipulatorFile> files);

}  // namespace densik::io
