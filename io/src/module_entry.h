// One entry of a description file's `modules` list: a module of one kind, possibly repeated.
// Internal to densik_io.
#pragma once

#include <string>

#include <yaml-cpp/yaml.h>

#include "densik/io/manipulator_file.h"
#include "densik/module.h"
#include "yaml_fields.h"

namespace densik::io::internal {

struct ModuleEntry {
  Module module;
  int repeat = 1;
  std::string name;  ///< Empty when the entry has none.
  YAML::Mark name_mark;
  std::string path;  ///< e.g. "modules[2]".
};

/// Reads one entry (kind revolute, prismatic, fixed, binary or custom).
/// @throws FileError on anything the schema does not allow.
ModuleEntry ReadModuleEntry(const Context& context, const YAML::Node& node, const std::string& path,
                            const Units& units, const ManipulatorFileLimits& limits);

}  // namespace densik::io::internal
