#include "densik/wire/manipulator.h"

#include "densik/wire/geometry.h"

namespace densik::wire {

void FromManipulator(const Manipulator& manipulator, const ArmSettings& settings,
                     const std::string& length_unit, const SectionDensities& densities,
                     bool is_default, v1::Manipulator* out) {
  out->set_name(manipulator.name());
  ToWire(manipulator.base(), out->mutable_base());
  for (const Module& module : manipulator.modules()) {
    v1::Module* m = out->add_modules();
    m->set_kind(module.kind);
    for (const ModuleState& state : module.states) {
      v1::ModuleState* s = m->add_states();
      ToWire(state.transform, s->mutable_transform());
      for (const Eigen::Vector2d& p : state.body) {
        v1::Point2D* q = s->add_body();
        q->set_x(p.x());
        q->set_y(p.y());
      }
    }
  }
  out->set_reach(manipulator.Reach());
  out->mutable_density_grid()->set_cell_size(densities.spec().cell_size);
  out->mutable_density_grid()->set_orientation_bins(densities.spec().orientation_bins);
  out->set_density_bytes(densities.memory_bytes());
  out->set_is_default(is_default);
  out->set_length_unit(length_unit);
  out->set_default_tolerance(settings.tolerance);
  out->mutable_sector_arms()->set_b_arm(settings.sectors.b_arm);
  out->mutable_sector_arms()->set_c_arm(settings.sectors.c_arm);
  out->set_length_scale_squared(settings.length_scale_squared);
}

}  // namespace densik::wire
