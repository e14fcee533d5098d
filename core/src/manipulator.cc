#include "densik/manipulator.h"

#include <bit>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace densik {

Manipulator::Manipulator(std::string name, std::vector<Module> modules, Pose2 base)
    : name_(std::move(name)), modules_(std::move(modules)), base_(base) {
  if (modules_.empty()) throw std::invalid_argument("manipulator: needs at least one module");
  for (const Module& m : modules_) {
    if (m.states.empty()) throw std::invalid_argument("manipulator: a module has no state");
  }
  identical_modules_ = true;
  for (const Module& m : modules_) {
    if (!m.SameStatesAs(modules_.front())) identical_modules_ = false;
  }
  for (const Module& m : modules_) reach_ += m.Reach();
}

bool Manipulator::ValidStates(std::span<const int> states) const {
  if (states.size() != modules_.size()) return false;
  for (size_t i = 0; i < states.size(); ++i) {
    if (states[i] < 0 || states[i] >= static_cast<int>(modules_[i].states.size())) return false;
  }
  return true;
}

std::vector<Pose2> Manipulator::ForwardKinematics(std::span<const int> states) const {
  return ForwardKinematics(states, base_);
}

std::vector<Pose2> Manipulator::ForwardKinematics(std::span<const int> states,
                                                  const Pose2& base) const {
  if (!ValidStates(states)) throw std::invalid_argument("forward kinematics: invalid states");
  std::vector<Pose2> frames;
  frames.reserve(states.size());
  Pose2 frame = base;
  for (size_t i = 0; i < states.size(); ++i) {
    frame = frame * modules_[i].states[static_cast<size_t>(states[i])].transform;
    frames.push_back(frame);
  }
  return frames;
}

Pose2 Manipulator::EndEffector(std::span<const int> states) const {
  return ForwardKinematics(states).back();
}

uint64_t ModelFingerprint(const Manipulator& manipulator) {
  // FNV-1a over the little-endian bytes of every number: a stable, dependency-free digest
  // (not a cryptographic one: it guards against mismatched data, not against an adversary).
  uint64_t hash = 0xcbf29ce484222325ULL;
  auto mix = [&hash](uint64_t word) {
    for (int b = 0; b < 8; ++b) {
      hash ^= (word >> (8 * b)) & 0xffU;
      hash *= 0x100000001b3ULL;
    }
  };
  auto mix_double = [&mix](double v) { mix(std::bit_cast<uint64_t>(v == 0.0 ? 0.0 : v)); };
  mix(static_cast<uint64_t>(manipulator.num_modules()));
  for (const Module& module : manipulator.modules()) {
    mix(module.states.size());
    for (const ModuleState& state : module.states) {
      mix_double(state.transform.x());
      mix_double(state.transform.y());
      mix_double(state.transform.theta());
      mix(state.body.size());
      for (const Eigen::Vector2d& p : state.body) {
        mix_double(p.x());
        mix_double(p.y());
      }
    }
  }
  return hash;
}

Manipulator MakePaperManipulator(int num_modules) {
  if (num_modules < 1) throw std::invalid_argument("paper manipulator: needs >= 1 module");
  const Module module = MakeRevoluteModule(5, 18.0 * std::numbers::pi / 180.0, 1.0);
  return Manipulator("paper-" + std::to_string(num_modules),
                     std::vector<Module>(static_cast<size_t>(num_modules), module));
}

}  // namespace densik
