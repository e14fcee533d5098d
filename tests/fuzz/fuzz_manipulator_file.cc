// libFuzzer target: the manipulator description reader (io/manipulator_file.h) on arbitrary
// text. Every malformed file must give FileError naming the file, nothing else; an accepted
// file must make an arm within the reader's limits whose every state is finite, with settings
// that are positive and finite, and whose forward kinematics stay finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "densik/density_memory.h"
#include "densik/io/manipulator_file.h"
#include "fuzz_support.h"

namespace {

// Small bounds, so that an accepted file stays cheap to check.
densik::io::ManipulatorFileLimits FuzzLimits() {
  densik::io::ManipulatorFileLimits limits;
  limits.max_density_bytes = size_t{64} << 20;
  limits.max_modules = 64;
  limits.max_states = 64;
  limits.max_body_points = 64;
  limits.max_total_body_points = 4096;
  return limits;
}

void CheckArm(const densik::io::ManipulatorFile& file,
              const densik::io::ManipulatorFileLimits& limits) {
  const densik::Manipulator& arm = file.arm.manipulator;
  const densik::ArmSettings& settings = file.arm.settings;
  DENSIK_FUZZ_CHECK(arm.num_modules() >= 1 && arm.num_modules() <= limits.max_modules);
  DENSIK_FUZZ_CHECK(file.module_names.size() == static_cast<size_t>(arm.num_modules()));
  for (const densik::Module& module : arm.modules()) {
    DENSIK_FUZZ_CHECK(!module.states.empty() &&
                      module.states.size() <= static_cast<size_t>(limits.max_states));
    for (const densik::ModuleState& state : module.states) {
      DENSIK_FUZZ_CHECK(std::isfinite(state.transform.x()) && std::isfinite(state.transform.y()) &&
                        std::isfinite(state.transform.theta()));
      DENSIK_FUZZ_CHECK(!state.body.empty());
      for (const Eigen::Vector2d& p : state.body) DENSIK_FUZZ_CHECK(p.allFinite());
    }
  }
  DENSIK_FUZZ_CHECK(settings.density.cell_size > 0 && std::isfinite(settings.density.cell_size));
  DENSIK_FUZZ_CHECK(settings.density.orientation_bins >= 1);
  DENSIK_FUZZ_CHECK(settings.tolerance > 0 && std::isfinite(settings.tolerance));
  DENSIK_FUZZ_CHECK(settings.length_scale_squared > 0 &&
                    std::isfinite(settings.length_scale_squared));
  DENSIK_FUZZ_CHECK(densik::EstimateDensityMemoryBytes(arm, settings.density) <=
                    limits.max_density_bytes);
  const std::vector<int> zeros(static_cast<size_t>(arm.num_modules()), 0);
  const densik::Pose2 end = arm.EndEffector(zeros);
  DENSIK_FUZZ_CHECK(std::isfinite(end.x()) && std::isfinite(end.y()));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const densik::io::ManipulatorFileLimits limits = FuzzLimits();
  try {
    CheckArm(densik::io::ParseManipulatorFile(text, "fuzz.yaml", limits), limits);
  } catch (const densik::io::FileError& e) {
    DENSIK_FUZZ_CHECK(e.where().file == "fuzz.yaml");
  }
  return 0;
}
