#include "densik/io/manipulator_file.h"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "densik/density_memory.h"
#include "module_entry.h"
#include "yaml_fields.h"

namespace densik::io {
namespace {

using internal::Context;
using internal::Fail;
using internal::Fields;
using internal::Units;

// Larger description files are not descriptions; refused before they are read into memory.
constexpr uintmax_t kMaxFileBytes = 16 << 20;

// Everything the file says, read and checked before any of it is put together.
struct Description {
  std::string name;
  SourceLocation name_location;
  Pose2 base;
  std::vector<Module> modules;
  std::vector<std::string> module_names;
  std::optional<double> cell_size;
  std::optional<int> orientation_bins;
  std::optional<double> tolerance;
  YAML::Mark modules_mark;
  YAML::Mark density_mark;
};

Units ReadUnits(const Context& context, const Fields& top) {
  Units units;
  if (top.Has("unit")) {
    const std::string unit = internal::ReadString(context, top.Find("unit"), "unit");
    if (unit == "m") {
      units.unit_per_metre = 1.0;
    } else if (unit == "cm") {
      units.unit_per_metre = 100.0;
    } else if (unit == "mm") {
      units.unit_per_metre = 1000.0;
    } else {
      Fail(context, top.Find("unit").Mark(), "unit", "unknown unit '" + unit + "' (m, cm or mm)");
    }
  }
  if (top.Has("angle_unit")) {
    const std::string unit = internal::ReadString(context, top.Find("angle_unit"), "angle_unit");
    if (unit != "rad" && unit != "deg") {
      Fail(context, top.Find("angle_unit").Mark(), "angle_unit",
           "unknown angle unit '" + unit + "' (rad or deg)");
    }
    units.degrees = unit == "deg";
  }
  return units;
}

// Names become cache file names and appear in logs: a plain word only.
bool PlainName(const std::string& name) {
  if (name.empty() || name.size() > 64 || name[0] == '.' || name[0] == '-') return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

void ReadName(const Context& context, const Fields& top, Description& d) {
  const YAML::Node node = top.Get("name");
  d.name = internal::ReadString(context, node, "name");
  d.name_location = {context.file, node.Mark().line + 1, node.Mark().column + 1};
  if (!PlainName(d.name)) {
    Fail(context, node.Mark(), "name",
         "'" + d.name +
             "' is not a plain name (1 to 64 letters, digits, '-', '_' or '.', not "
             "starting with '.' or '-')");
  }
}

// The names of an entry's modules, checked against those already given.
void AddModuleNames(const Context& context, const internal::ModuleEntry& entry,
                    std::map<std::string, std::string>& seen, Description& d) {
  for (int k = 0; k < entry.repeat; ++k) {
    if (entry.name.empty()) {
      d.module_names.emplace_back();
      continue;
    }
    const std::string name =
        entry.repeat == 1 ? entry.name : entry.name + "[" + std::to_string(k) + "]";
    const auto [it, inserted] = seen.emplace(name, entry.path);
    if (!inserted) {
      Fail(context, entry.name_mark, entry.path + ".name",
           "duplicate module name '" + name + "' (also " + it->second + ")");
    }
    d.module_names.push_back(name);
  }
}

void ReadModules(const Context& context, const Fields& top, const Units& units,
                 const ManipulatorFileLimits& limits, Description& d) {
  const YAML::Node node = top.Get("modules");
  d.modules_mark = node.Mark();
  const std::vector<YAML::Node> items =
      internal::ReadSequence(context, node, "modules", limits.max_modules);
  if (items.empty()) Fail(context, node.Mark(), "modules", "no modules");
  std::map<std::string, std::string> seen;
  size_t total_points = 0;
  for (size_t i = 0; i < items.size(); ++i) {
    const std::string path = internal::ItemPath("modules", i);
    internal::ModuleEntry entry = internal::ReadModuleEntry(context, items[i], path, units, limits);
    if (d.modules.size() + static_cast<size_t>(entry.repeat) >
        static_cast<size_t>(limits.max_modules)) {
      Fail(context, items[i].Mark(), path,
           "more than " + std::to_string(limits.max_modules) + " modules in all");
    }
    size_t points = 0;
    for (const ModuleState& state : entry.module.states) points += state.body.size();
    total_points += points * static_cast<size_t>(entry.repeat);
    if (total_points > limits.max_total_body_points) {
      Fail(context, items[i].Mark(), path,
           "more than " + std::to_string(limits.max_total_body_points) + " body points in all");
    }
    AddModuleNames(context, entry, seen, d);
    d.modules.insert(d.modules.end(), static_cast<size_t>(entry.repeat), entry.module);
  }
}

void ReadSettings(const Context& context, const Fields& top, const Units& units, Description& d) {
  if (top.Has("base")) d.base = internal::ReadPose(context, top.Find("base"), "base", units);
  if (top.Has("tolerance")) {
    d.tolerance = internal::ReadLength(context, top.Find("tolerance"), "tolerance", units,
                                       /*positive=*/false);
  }
  d.density_mark = top.mark();
  if (!top.Has("density")) return;
  d.density_mark = top.Find("density").Mark();
  const Fields density(context, top.Find("density"), "density", {"cell_size", "orientation_bins"});
  if (density.Has("cell_size")) {
    d.cell_size = internal::ReadLength(context, density.Find("cell_size"),
                                       density.Path("cell_size"), units, /*positive=*/true);
  }
  if (density.Has("orientation_bins")) {
    d.orientation_bins = internal::ReadInteger(context, density.Find("orientation_bins"),
                                               density.Path("orientation_bins"), 1, 3600);
  }
}

Description ReadDescription(const Context& context, const YAML::Node& root,
                            const ManipulatorFileLimits& limits) {
  if (!root.IsDefined() || root.IsNull()) {
    Fail(context, root.Mark(), "", "empty file (expected a manipulator description)");
  }
  const Fields top(context, root, "",
                   {"name", "unit", "angle_unit", "base", "modules", "density", "tolerance"});
  Description d;
  const Units units = ReadUnits(context, top);
  ReadName(context, top, d);
  ReadModules(context, top, units, limits, d);
  ReadSettings(context, top, units, d);
  return d;
}

std::string Mebibytes(size_t bytes) {
  std::ostringstream out;
  out << std::fixed;
  out.precision(1);
  out << static_cast<double>(bytes) / (1 << 20) << " MiB";
  return out.str();
}

ManipulatorFile Assemble(const Context& context, Description d,
                         const ManipulatorFileLimits& limits) {
  std::optional<ArmModel> arm;
  try {
    arm = MakeArmModel(Manipulator(d.name, std::move(d.modules), d.base), "m");
  } catch (const std::invalid_argument& e) {
    // Finite values whose reach overflows (coordinates near 1e308) leave no length scale.
    Fail(context, d.modules_mark, "modules", e.what());
  }
  ManipulatorFile file{std::move(*arm), d.name_location, std::move(d.module_names)};
  ArmSettings& settings = file.arm.settings;
  if (d.cell_size) settings.density.cell_size = *d.cell_size;
  if (d.orientation_bins) settings.density.orientation_bins = *d.orientation_bins;
  if (d.tolerance) settings.tolerance = *d.tolerance;
  const size_t bytes = EstimateDensityMemoryBytes(file.arm.manipulator, settings.density);
  if (bytes > limits.max_density_bytes) {
    std::ostringstream message;
    message << "the density functions would take about " << Mebibytes(bytes)
            << ", more than the limit of " << Mebibytes(limits.max_density_bytes) << " (cell_size "
            << settings.density.cell_size << " m, orientation_bins "
            << settings.density.orientation_bins << "): use coarser cells or fewer bins";
    Fail(context, d.density_mark, "density", message.str());
  }
  return file;
}

}  // namespace

ManipulatorFile ParseManipulatorFile(std::string_view text, const std::string& file_name,
                                     const ManipulatorFileLimits& limits) {
  const Context context{file_name};
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    Fail(context, e.mark, "", "malformed YAML: " + e.msg);
  }
  return Assemble(context, ReadDescription(context, root, limits), limits);
}

ManipulatorFile ReadManipulatorFile(const std::filesystem::path& path,
                                    const ManipulatorFileLimits& limits) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError({name, 0, 0}, "", std::string("cannot open: ") + std::strerror(errno));
  std::error_code error;
  const uintmax_t size = std::filesystem::file_size(path, error);
  if (!error && size > kMaxFileBytes) {
    throw FileError({name, 0, 0}, "", "larger than 16 MiB: not a manipulator description");
  }
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw FileError({name, 0, 0}, "", "cannot read");
  return ParseManipulatorFile(text, name, limits);
}

}  // namespace densik::io
