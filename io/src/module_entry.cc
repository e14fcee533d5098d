#include "module_entry.h"

#include <optional>
#include <stdexcept>
#include <vector>

#include "densik/module_kinds.h"

namespace densik::io::internal {
namespace {

// What the readers of each kind share.
struct EntryReader {
  const Context& context;
  const Fields& fields;
  const Units& units;
  const ManipulatorFileLimits& limits;

  std::vector<YAML::Node> States(std::string_view key) const {
    const YAML::Node node = fields.Get(key);
    std::vector<YAML::Node> items =
        ReadSequence(context, node, fields.Path(key), limits.max_states);
    if (items.empty()) Fail(context, node.Mark(), fields.Path(key), "no states");
    return items;
  }

  // A state of a fixed, binary or custom module: {x, y, theta, body} or [x, y, theta].
  StateSpec State(const YAML::Node& node, const std::string& path) const {
    if (node.IsSequence()) return {ReadPose(context, node, path, units), std::nullopt};
    const Fields state(context, node, path, {"x", "y", "theta", "body"});
    StateSpec spec;
    spec.transform = ReadPoseFields(context, state, units);
    if (state.Has("body")) {
      spec.body =
          ReadBody(context, state.Find("body"), state.Path("body"), units, limits.max_body_points);
    }
    return spec;
  }
};

Module ReadListedRevolute(const EntryReader& r, double length) {
  std::vector<double> angles;
  const std::vector<YAML::Node> items = r.States("angles");
  for (size_t s = 0; s < items.size(); ++s) {
    angles.push_back(ReadAngle(r.context, items[s], ItemPath(r.fields.Path("angles"), s), r.units));
  }
  return MakeRevoluteModuleFromAngles(angles, length);
}

Module ReadSpacedRevolute(const EntryReader& r, double length) {
  const YAML::Node count_node = r.fields.Get("count");
  const int count =
      ReadInteger(r.context, count_node, r.fields.Path("count"), 0, r.limits.max_states);
  if (count == 0) Fail(r.context, count_node.Mark(), r.fields.Path("count"), "no states");
  const double step = ReadAngle(r.context, r.fields.Get("step"), r.fields.Path("step"), r.units);
  return MakeRevoluteModule(count, step, length);
}

Module ReadRevolute(const EntryReader& r) {
  const double length = ReadLength(r.context, r.fields.Get("length"), r.fields.Path("length"),
                                   r.units, /*positive=*/true);
  const bool listed = r.fields.Has("angles");
  if (listed == (r.fields.Has("count") || r.fields.Has("step"))) {
    Fail(r.context, r.fields.mark(), r.fields.path(), "give either angles or count and step");
  }
  return listed ? ReadListedRevolute(r, length) : ReadSpacedRevolute(r, length);
}

Module ReadPrismatic(const EntryReader& r) {
  std::vector<double> extensions;
  const std::vector<YAML::Node> items = r.States("extensions");
  for (size_t s = 0; s < items.size(); ++s) {
    extensions.push_back(ReadLength(r.context, items[s], ItemPath(r.fields.Path("extensions"), s),
                                    r.units, /*positive=*/false));
  }
  const YAML::Node axis = r.fields.Find("axis");
  if (!axis.IsDefined()) return MakePrismaticModule(0.0, extensions);
  if (!axis.IsSequence()) {
    return MakePrismaticModule(ReadAngle(r.context, axis, r.fields.Path("axis"), r.units),
                               extensions);
  }
  // A direction: unitless, so not converted.
  const std::vector<YAML::Node> xy = ReadSequence(r.context, axis, r.fields.Path("axis"), 2);
  if (xy.size() != 2) Fail(r.context, axis.Mark(), r.fields.Path("axis"), "expected [x, y]");
  const Eigen::Vector2d direction(ReadNumber(r.context, xy[0], ItemPath(r.fields.Path("axis"), 0)),
                                  ReadNumber(r.context, xy[1], ItemPath(r.fields.Path("axis"), 1)));
  if (direction.norm() == 0.0) {
    Fail(r.context, axis.Mark(), r.fields.Path("axis"), "the axis must not be zero");
  }
  return MakePrismaticModule(direction, extensions);
}

Module ReadFixed(const EntryReader& r) {
  StateSpec spec;
  spec.transform =
      ReadPose(r.context, r.fields.Get("transform"), r.fields.Path("transform"), r.units);
  if (r.fields.Has("body")) {
    spec.body = ReadBody(r.context, r.fields.Find("body"), r.fields.Path("body"), r.units,
                         r.limits.max_body_points);
  }
  return MakeFixedModule(spec);
}

std::vector<StateSpec> ReadStates(const EntryReader& r) {
  std::vector<StateSpec> states;
  const std::vector<YAML::Node> items = r.States("states");
  for (size_t s = 0; s < items.size(); ++s) {
    states.push_back(r.State(items[s], ItemPath(r.fields.Path("states"), s)));
  }
  return states;
}

Module ReadBinary(const EntryReader& r) {
  const std::vector<StateSpec> states = ReadStates(r);
  if (states.size() != 2) {
    Fail(r.context, r.fields.Get("states").Mark(), r.fields.Path("states"),
         "a binary module has exactly two states, not " + std::to_string(states.size()));
  }
  return MakeBinaryModule(states[0], states[1]);
}

Module ReadCustom(const EntryReader& r) { return MakeCustomModule(ReadStates(r)); }

struct Kind {
  std::string_view name;
  std::initializer_list<std::string_view> keys;
  Module (*read)(const EntryReader&);
};

const Kind kKinds[] = {
    {"revolute", {"kind", "name", "repeat", "length", "angles", "count", "step"}, ReadRevolute},
    {"prismatic", {"kind", "name", "repeat", "axis", "extensions"}, ReadPrismatic},
    {"fixed", {"kind", "name", "repeat", "transform", "body"}, ReadFixed},
    {"binary", {"kind", "name", "repeat", "states"}, ReadBinary},
    {"custom", {"kind", "name", "repeat", "states"}, ReadCustom},
};

const Kind& FindKind(const Context& context, const YAML::Node& entry, const std::string& path) {
  // Only the kind tells which keys are allowed, so it is looked up before the strict read.
  if (!entry.IsMap()) Fail(context, entry.Mark(), path, "expected a map of keys");
  const YAML::Node kind_node = entry["kind"];
  if (!kind_node.IsDefined()) Fail(context, entry.Mark(), path + ".kind", "missing key");
  const std::string kind = ReadString(context, kind_node, path + ".kind");
  for (const Kind& k : kKinds) {
    if (k.name == kind) return k;
  }
  Fail(context, kind_node.Mark(), path + ".kind",
       "unknown kind '" + kind + "' (expected revolute, prismatic, fixed, binary or custom)");
}

}  // namespace

ModuleEntry ReadModuleEntry(const Context& context, const YAML::Node& node, const std::string& path,
                            const Units& units, const ManipulatorFileLimits& limits) {
  const Kind& kind = FindKind(context, node, path);
  const Fields fields(context, node, path, kind.keys);
  ModuleEntry entry;
  entry.path = path;
  if (fields.Has("repeat")) {
    entry.repeat =
        ReadInteger(context, fields.Find("repeat"), fields.Path("repeat"), 1, limits.max_modules);
  }
  if (fields.Has("name")) {
    entry.name = ReadString(context, fields.Find("name"), fields.Path("name"));
    entry.name_mark = fields.Find("name").Mark();
    if (entry.name.empty()) Fail(context, entry.name_mark, fields.Path("name"), "an empty name");
  }
  try {
    entry.module = kind.read(EntryReader{context, fields, units, limits});
  } catch (const std::invalid_argument& e) {
    // The reads above check every value; this only guards what they could have missed.
    Fail(context, fields.mark(), path, e.what());
  }
  return entry;
}

}  // namespace densik::io::internal
