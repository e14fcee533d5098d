#include <map>
#include <string>

#include "densik/io/manipulator_file.h"

namespace densik::io {

void CheckDistinctNames(std::span<const ManipulatorFile> files) {
  std::map<std::string, const ManipulatorFile*> seen;
  for (const ManipulatorFile& file : files) {
    const std::string& name = file.arm.manipulator.name();
    const auto [it, inserted] = seen.emplace(name, &file);
    if (inserted) continue;
    const SourceLocation& first = it->second->name_location;
    throw FileError(file.name_location, "name",
                    "duplicate manipulator name '" + name + "' (also in " + first.file + ":" +
                        std::to_string(first.line) + ")");
  }
}

}  // namespace densik::io
