// Bad manipulator description files: each refused with an error naming the file, the line and
// column, and the key.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "densik/io/manipulator_file.h"

namespace densik::io {
namespace {

struct BadFile {
  const char* what;      // the case
  const char* text;      // the file
  const char* location;  // "LINE:COLUMN"
  const char* key;       // the key the error names
  const char* message;   // part of the message
};

// Lines and columns count from 1 as editors do; each file starts on the line after R"(.
const BadFile kBadFiles[] = {
    {"unknown kind", R"(name: a
modules:
  - kind: revlute
    length: 1
)",
     "3:11", "modules[0].kind", "unknown kind 'revlute'"},
    {"misspelt key in a module", R"(name: a
modules:
  - kind: revolute
    lenght: 1
    angles: [0]
)",
     "4:5", "modules[0].lenght", "unknown key"},
    {"unknown top-level key", R"(name: a
modulez: []
)",
     "2:1", "modulez", "unknown key"},
    {"duplicate key", R"(name: a
name: b
modules: [{kind: fixed, transform: [1, 0, 0]}]
)",
     "2:1", "name", "duplicate key"},
    {"missing kind", R"(name: a
modules:
  - length: 1
)",
     "3:5", "modules[0].kind", "missing key"},
    {"missing length", R"(name: a
modules:
  - kind: revolute
    angles: [0]
)",
     "3:5", "modules[0].length", "missing key"},
    {"missing name", R"(modules: [{kind: fixed, transform: [1, 0, 0]}]
)",
     "1:1", "name", "missing key"},
    {"no angles", R"(name: a
modules:
  - kind: revolute
    length: 1
    angles: []
)",
     "5:13", "modules[0].angles", "no states"},
    {"count zero", R"(name: a
modules:
  - {kind: revolute, length: 1, count: 0, step: 0.1}
)",
     "3:40", "modules[0].count", "no states"},
    {"no extensions", R"(name: a
modules:
  - {kind: prismatic, extensions: []}
)",
     "3:35", "modules[0].extensions", "no states"},
    {"no custom states", R"(name: a
modules:
  - kind: custom
    states: []
)",
     "4:13", "modules[0].states", "no states"},
    {"no modules", R"(name: a
modules: []
)",
     "2:10", "modules", "no modules"},
    {"binary of three states", R"(name: a
modules:
  - kind: binary
    states: [[1, 0, 0], [1, 0, 0.1], [1, 0, 0.2]]
)",
     "4:13", "modules[0].states", "exactly two states"},
    {"angles and count", R"(name: a
modules:
  - {kind: revolute, length: 1, angles: [0], count: 1, step: 0}
)",
     "3:5", "modules[0]", "either angles or count and step"},
    {"infinite length", R"(name: a
modules:
  - kind: revolute
    length: .inf
    angles: [0]
)",
     "4:13", "modules[0].length", "not a finite number"},
    {"negative length", R"(name: a
modules:
  - kind: revolute
    length: -0.5
    angles: [0]
)",
     "4:13", "modules[0].length", "must be positive"},
    {"negative extension", R"(name: a
modules:
  - {kind: prismatic, extensions: [0.1, -0.1]}
)",
     "3:41", "modules[0].extensions[1]", "must be non-negative"},
    {"not-a-number angle", R"(name: a
modules:
  - {kind: revolute, length: 1, angles: [0, .nan]}
)",
     "3:45", "modules[0].angles[1]", "not a finite number"},
    {"word for a number", R"(name: a
modules:
  - {kind: revolute, length: one, angles: [0]}
)",
     "3:30", "modules[0].length", "expected a number, not 'one'"},
    {"negative cell size", R"(name: a
modules: [{kind: fixed, transform: [1, 0, 0]}]
density:
  cell_size: -0.1
)",
     "4:14", "density.cell_size", "must be positive"},
    {"non-finite tolerance", R"(name: a
modules: [{kind: fixed, transform: [1, 0, 0]}]
tolerance: .nan
)",
     "3:12", "tolerance", "not a finite number"},
    {"repeat zero", R"(name: a
modules:
  - kind: revolute
    length: 1
    angles: [0]
    repeat: 0
)",
     "6:13", "modules[0].repeat", "must be in [1, 1024]"},
    {"too many modules", R"(name: a
modules:
  - {kind: fixed, transform: [1, 0, 0], repeat: 1000}
  - {kind: fixed, transform: [1, 0, 0], repeat: 1000}
)",
     "4:5", "modules[1]", "more than 1024 modules"},
    {"duplicate module names", R"(name: a
modules:
  - {kind: fixed, name: link, transform: [1, 0, 0]}
  - {kind: fixed, name: link, transform: [1, 0, 0]}
)",
     "4:25", "modules[1].name", "duplicate module name 'link' (also modules[0])"},
    {"a repeated name clashing", R"(name: a
modules:
  - {kind: fixed, name: link, transform: [1, 0, 0], repeat: 2}
  - {kind: fixed, name: "link[1]", transform: [1, 0, 0]}
)",
     "4:25", "modules[1].name", "duplicate module name 'link[1]'"},
    {"body without a point", R"(name: a
modules:
  - kind: fixed
    transform: [1, 0, 0]
    body: []
)",
     "5:11", "modules[0].body", "at least one point"},
    {"custom body without a point", R"(name: a
modules:
  - kind: custom
    states:
      - {x: 1, body: []}
)",
     "5:22", "modules[0].states[0].body", "at least one point"},
    {"point of three numbers", R"(name: a
modules:
  - kind: fixed
    transform: [1, 0, 0]
    body: [[0, 0, 0]]
)",
     "5:12", "modules[0].body[0]", "more than 2 items"},
    {"unknown unit", R"(name: a
unit: inch
modules: [{kind: fixed, transform: [1, 0, 0]}]
)",
     "2:7", "unit", "unknown unit 'inch'"},
    {"unknown angle unit", R"(name: a
angle_unit: degrees
modules: [{kind: fixed, transform: [1, 0, 0]}]
)",
     "2:13", "angle_unit", "unknown angle unit 'degrees'"},
    {"name that is a path", R"(name: ../../etc/a
modules: [{kind: fixed, transform: [1, 0, 0]}]
)",
     "1:7", "name", "not a plain name"},
    {"base of two numbers", R"(name: a
base: [1, 2]
modules: [{kind: fixed, transform: [1, 0, 0]}]
)",
     "2:7", "base", "expected [x, y, theta]"},
    {"zero prismatic axis", R"(name: a
modules:
  - {kind: prismatic, axis: [0, 0], extensions: [1]}
)",
     "3:29", "modules[0].axis", "must not be zero"},
    {"reach beyond the doubles", R"(name: a
modules:
  - {kind: fixed, transform: [1e308, 1e308, 0]}
)",
     "3:3", "modules", "length scale"},
    {"orientation bins not an integer", R"(name: a
modules: [{kind: fixed, transform: [1, 0, 0]}]
density: {orientation_bins: 60.5}
)",
     "3:29", "density.orientation_bins", "expected an integer"},
};

std::string Describe(const std::exception& e) { return e.what(); }

TEST(BadManipulatorFile, EachIsRefusedNamingFileLineAndKey) {
  for (const BadFile& bad : kBadFiles) {
    SCOPED_TRACE(bad.what);
    try {
      ParseManipulatorFile(bad.text, "bad.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const FileError& e) {
      const std::string expected = std::string("bad.yaml:") + bad.location + ": " + bad.key + ": ";
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(expected, 0), 0u) << message;
      EXPECT_NE(message.find(bad.message), std::string::npos) << message;
      EXPECT_EQ(e.key(), bad.key);
      EXPECT_EQ(e.where().file, "bad.yaml");
    }
  }
}

TEST(BadManipulatorFile, MalformedYamlNamesWhereTheParserStopped) {
  try {
    ParseManipulatorFile("name: a\nmodules: [\n  {kind: fixed\n", "bad.yaml");
    FAIL() << "accepted";
  } catch (const FileError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("bad.yaml:", 0), 0u) << message;
    EXPECT_NE(message.find("malformed YAML"), std::string::npos) << message;
    EXPECT_GE(e.where().line, 2) << message;
    EXPECT_GT(e.where().column, 0) << message;
  }
}

TEST(BadManipulatorFile, AnEmptyFileOrAListIsNotADescription) {
  EXPECT_THROW(ParseManipulatorFile("", "bad.yaml"), FileError);
  EXPECT_THROW(ParseManipulatorFile("# nothing\n", "bad.yaml"), FileError);
  EXPECT_THROW(ParseManipulatorFile("- 1\n- 2\n", "bad.yaml"), FileError);
}

TEST(BadManipulatorFile, AMissingFileIsNamed) {
  const std::string path = "/nonexistent-densik-dir/arm.yaml";
  try {
    ReadManipulatorFile(path);
    FAIL() << "accepted";
  } catch (const FileError& e) {
    EXPECT_EQ(Describe(e), path + ": cannot open: No such file or directory");
    EXPECT_EQ(e.where().line, 0);
  }
}

TEST(BadManipulatorFile, AnErrorInAFileOnDiskNamesItsPath) {
  const std::filesystem::path path = std::filesystem::path(testing::TempDir()) / "typo.yaml";
  {
    std::ofstream out(path);
    out << "name: a\nmodules:\n  - {kind: revolute, length: 1, angle: [0]}\n";
  }
  try {
    ReadManipulatorFile(path);
    FAIL() << "accepted";
  } catch (const FileError& e) {
    EXPECT_EQ(Describe(e).rfind(path.string() + ":3:33: modules[0].angle: unknown key", 0), 0u)
        << e.what();
  }
}

// Aliases let a short file repeat a long body everywhere; the points are counted in all.
TEST(BadManipulatorFile, ABodyRepeatedByAliasesPastTheLimitIsRefused) {
  std::string text = "name: a\nmodules:\n  - kind: custom\n    repeat: 300\n    states:\n";
  text += "      - {x: 1, body: &b [";
  for (int i = 0; i < 4000; ++i) text += "[0, 0], ";
  text += "[1, 0]]}\n";
  for (int i = 0; i < 3; ++i) text += "      - {x: 1, body: *b}\n";
  try {
    ParseManipulatorFile(text, "alias.yaml");
    FAIL() << "accepted";
  } catch (const FileError& e) {
    EXPECT_EQ(Describe(e).rfind("alias.yaml:3:5: modules[0]: more than 1048576 body points", 0), 0u)
        << e.what();
  }
}

// The density memory is estimated before anything is built, and the limit is the caller's.
TEST(BadManipulatorFile, ADensityGridBeyondTheMemoryLimitIsRefused) {
  const std::string arm = R"(name: a
modules:
  - {kind: revolute, length: 1, count: 5, step: 0.3, repeat: 17}
)";
  ManipulatorFileLimits limits;
  limits.max_density_bytes = 1 << 20;
  try {
    ParseManipulatorFile(arm, "big.yaml", limits);
    FAIL() << "accepted";
  } catch (const FileError& e) {
    // No density section: the error points at the file's start.
    EXPECT_EQ(Describe(e).rfind("big.yaml:1:1: density: the density functions would take", 0), 0u)
        << e.what();
  }
  try {
    ParseManipulatorFile(arm + "density:\n  cell_size: 0.01\n", "big.yaml");  // default limit
    FAIL() << "accepted";
  } catch (const FileError& e) {
    EXPECT_EQ(Describe(e).rfind("big.yaml:5:3: density: the density functions would take", 0), 0u)
        << e.what();
    EXPECT_NE(Describe(e).find("more than the limit of 1024.0 MiB"), std::string::npos) << e.what();
  }
  limits.max_density_bytes = size_t{64} << 20;
  EXPECT_NO_THROW(ParseManipulatorFile(arm, "big.yaml", limits));
}

}  // namespace
}  // namespace densik::io
