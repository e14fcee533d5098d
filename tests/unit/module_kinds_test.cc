// The module kinds of module_kinds.h, checked against forward kinematics recomputed here from
// the kinds' parameters with plain trigonometry (never from the states the code built).
#include "densik/module_kinds.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "densik/manipulator.h"
#include "densik/module.h"
#include "densik/se2.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::Frame;
using test::WrapDifference;

// A transform as three numbers: rotate by theta after moving (x, y).
struct Motion {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

// The distal frame of `f` after a motion expressed in f.
Frame Compose(const Frame& f, const Motion& m) {
  return {f.x + m.x * std::cos(f.theta) - m.y * std::sin(f.theta),
          f.y + m.x * std::sin(f.theta) + m.y * std::cos(f.theta), f.theta + m.theta};
}

std::vector<Frame> Frames(const std::vector<Motion>& motions, Frame base = {}) {
  std::vector<Frame> out;
  for (const Motion& m : motions) out.push_back(base = Compose(base, m));
  return out;
}

void ExpectFrameNear(const Pose2& pose, const Frame& expected) {
  EXPECT_NEAR(pose.x(), expected.x, 1e-12);
  EXPECT_NEAR(pose.y(), expected.y, 1e-12);
  EXPECT_NEAR(WrapDifference(pose.theta() - expected.theta), 0.0, 1e-12);
}

void ExpectSegmentBody(const ModuleState& state, double x, double y) {
  ASSERT_EQ(state.body.size(), 2u);
  EXPECT_EQ(state.body[0], Eigen::Vector2d(0.0, 0.0));
  EXPECT_NEAR(state.body[1].x(), x, 1e-15);
  EXPECT_NEAR(state.body[1].y(), y, 1e-15);
}

TEST(RevoluteAnglesModule, StatesRotateThenTranslateTheLength) {
  const std::vector<double> angles = {-0.7, 0.0, 0.25, 1.9};
  const Module module = MakeRevoluteModuleFromAngles(angles, 0.35);
  ASSERT_EQ(module.states.size(), angles.size());
  for (size_t s = 0; s < angles.size(); ++s) {
    SCOPED_TRACE(s);
    const ModuleState& state = module.states[s];
    ExpectFrameNear(state.transform,
                    {0.35 * std::cos(angles[s]), 0.35 * std::sin(angles[s]), angles[s]});
    ExpectSegmentBody(state, 0.35 * std::cos(angles[s]), 0.35 * std::sin(angles[s]));
  }
  EXPECT_NEAR(module.Reach(), 0.35, 1e-15);
}

TEST(RevoluteAnglesModule, EquallySpacedAnglesGiveTheCountAndStepModule) {
  const double step = 18.0 * std::numbers::pi / 180.0;
  const Module listed = MakeRevoluteModuleFromAngles({-2 * step, -step, 0.0, step, 2 * step}, 1.0);
  EXPECT_TRUE(listed.SameStatesAs(MakeRevoluteModule(5, step, 1.0), 0.0));
}

TEST(RevoluteAnglesModule, RejectsNoAngleABadLengthAndANonFiniteAngle) {
  EXPECT_THROW(MakeRevoluteModuleFromAngles(std::vector<double>{}, 1.0), std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModuleFromAngles({0.1}, 0.0), std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModuleFromAngles({0.1}, -1.0), std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModuleFromAngles({0.1}, std::numeric_limits<double>::infinity()),
               std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModuleFromAngles({std::numeric_limits<double>::quiet_NaN()}, 1.0),
               std::invalid_argument);
}

TEST(PrismaticModule, StatesTranslateAlongTheAxisWithoutTurning) {
  const double axis = 0.6;
  const std::vector<double> extensions = {0.0, 0.2, 0.45};
  const Module module = MakePrismaticModule(axis, extensions);
  ASSERT_EQ(module.states.size(), 3u);
  for (size_t s = 0; s < extensions.size(); ++s) {
    SCOPED_TRACE(s);
    const double x = extensions[s] * std::cos(axis), y = extensions[s] * std::sin(axis);
    ExpectFrameNear(module.states[s].transform, {x, y, 0.0});
    ExpectSegmentBody(module.states[s], x, y);
  }
  EXPECT_NEAR(module.Reach(), 0.45, 1e-15);
}

TEST(PrismaticModule, AnAxisVectorIsNormalized) {
  const Module module = MakePrismaticModule(Eigen::Vector2d(3.0, 4.0), {0.5, 1.0});
  ExpectFrameNear(module.states[0].transform, {0.3, 0.4, 0.0});
  ExpectFrameNear(module.states[1].transform, {0.6, 0.8, 0.0});
}

TEST(PrismaticModule, RejectsNoExtensionANegativeOneAndABadAxis) {
  EXPECT_THROW(MakePrismaticModule(0.0, {}), std::invalid_argument);
  EXPECT_THROW(MakePrismaticModule(0.0, {0.1, -0.1}), std::invalid_argument);
  EXPECT_THROW(MakePrismaticModule(0.0, {std::numeric_limits<double>::infinity()}),
               std::invalid_argument);
  EXPECT_THROW(MakePrismaticModule(Eigen::Vector2d(0.0, 0.0), {0.1}), std::invalid_argument);
  EXPECT_THROW(MakePrismaticModule(std::numeric_limits<double>::quiet_NaN(), {0.1}),
               std::invalid_argument);
}

TEST(FixedModule, HasOneStateWithItsBodyOrTheSegment) {
  const Module plain = MakeFixedModule({Pose2(0.3, -0.1, 0.5), std::nullopt});
  ASSERT_EQ(plain.states.size(), 1u);
  ExpectFrameNear(plain.states[0].transform, {0.3, -0.1, 0.5});
  ExpectSegmentBody(plain.states[0], 0.3, -0.1);

  const std::vector<Eigen::Vector2d> body = {{0.0, 0.0}, {0.0, 0.2}, {0.3, 0.2}};
  const Module bent = MakeFixedModule({Pose2(0.3, 0.2, 0.0), body});
  EXPECT_EQ(bent.states[0].body, body);
}

TEST(BinaryModule, HasItsTwoStatesInOrder) {
  const Module module =
      MakeBinaryModule({Pose2(0.2, 0.0, 0.0), std::nullopt}, {Pose2(0.3, 0.05, 0.2), std::nullopt});
  ASSERT_EQ(module.states.size(), 2u);
  ExpectFrameNear(module.states[0].transform, {0.2, 0.0, 0.0});
  ExpectFrameNear(module.states[1].transform, {0.3, 0.05, 0.2});
  ExpectSegmentBody(module.states[1], 0.3, 0.05);
}

TEST(CustomModule, KeepsEveryStateAndBodyAndRejectsEmptyOrNonFiniteParts) {
  const std::vector<Eigen::Vector2d> wide = {{0.0, -0.1}, {0.5, -0.1}, {0.5, 0.1}};
  const Module module = MakeCustomModule({{Pose2(0.4, 0.0, 0.0), std::nullopt},
                                          {Pose2(0.5, 0.1, 0.3), wide},
                                          {Pose2(0.45, -0.1, -0.3), std::nullopt}},
                                         "truss");
  EXPECT_EQ(module.kind, "truss");
  ASSERT_EQ(module.states.size(), 3u);
  EXPECT_EQ(module.states[1].body, wide);
  ExpectFrameNear(module.states[2].transform, {0.45, -0.1, -0.3});
  ExpectSegmentBody(module.states[2], 0.45, -0.1);

  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(MakeCustomModule({}), std::invalid_argument);
  EXPECT_THROW(MakeCustomModule({{Pose2(0.1, 0.0, 0.0), std::vector<Eigen::Vector2d>{}}}),
               std::invalid_argument);
  EXPECT_THROW(MakeCustomModule({{Pose2(nan, 0.0, 0.0), std::nullopt}}), std::invalid_argument);
  EXPECT_THROW(MakeCustomModule({{Pose2(0.1, 0.0, 0.0), std::vector<Eigen::Vector2d>{{nan, 0.0}}}}),
               std::invalid_argument);
}

// A chain of every kind: the manipulator's forward kinematics against the frames composed
// here from the kinds' parameters.
TEST(MixedChain, ForwardKinematicsFollowsEveryKind) {
  const double axis = 0.25;
  const std::vector<Module> modules = {
      MakeRevoluteModuleFromAngles({-0.4, 0.3}, 0.5),
      MakePrismaticModule(axis, {0.1, 0.3}),
      MakeFixedModule({Pose2(0.2, 0.1, -0.2), std::nullopt}),
      MakeBinaryModule({Pose2(0.2, 0.0, 0.0), std::nullopt},
                       {Pose2(0.25, 0.05, 0.4), std::nullopt}),
      MakeCustomModule({{Pose2(0.4, 0.0, 0.0), std::nullopt},
                        {Pose2(0.35, 0.15, 0.5), std::nullopt},
                        {Pose2(0.35, -0.15, -0.5), std::nullopt}}),
  };
  const Pose2 base(1.0, -2.0, 0.7);
  const Manipulator arm("mixed", modules, base);
  EXPECT_FALSE(arm.identical_modules());
  const std::vector<int> states = {1, 0, 0, 1, 2};
  const std::vector<Frame> expected = Frames({{0.5 * std::cos(0.3), 0.5 * std::sin(0.3), 0.3},
                                              {0.1 * std::cos(axis), 0.1 * std::sin(axis), 0.0},
                                              {0.2, 0.1, -0.2},
                                              {0.25, 0.05, 0.4},
                                              {0.35, -0.15, -0.5}},
                                             {1.0, -2.0, 0.7});
  const std::vector<Pose2> frames = arm.ForwardKinematics(states);
  ASSERT_EQ(frames.size(), expected.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectFrameNear(frames[i], expected[i]);
  }
}

}  // namespace
}  // namespace densik
