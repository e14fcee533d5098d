#include "densik/manipulator.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "densik/module.h"
#include "densik/se2.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::ChainFrames;
using test::Frame;
using test::kDegree;
using test::PaperAngle;
using test::PaperJoints;
using test::WrapDifference;

void ExpectPoseNear(const Pose2& pose, const Frame& expected, double tolerance) {
  EXPECT_NEAR(pose.x(), expected.x, tolerance);
  EXPECT_NEAR(pose.y(), expected.y, tolerance);
  EXPECT_NEAR(WrapDifference(pose.theta() - expected.theta), 0.0, tolerance);
  EXPECT_GE(pose.theta(), -test::kPi);
  EXPECT_LT(pose.theta(), test::kPi);
}

std::vector<int> RandomStates(std::mt19937& rng, const Manipulator& m) {
  std::vector<int> states;
  for (const Module& module : m.modules()) {
    std::uniform_int_distribution<int> pick(0, static_cast<int>(module.states.size()) - 1);
    states.push_back(pick(rng));
  }
  return states;
}

TEST(PaperManipulatorTest, SeventeenUnitModulesOfFiveStates) {
  const Manipulator m = MakePaperManipulator(17);
  EXPECT_EQ(m.name(), "paper-17");
  ASSERT_EQ(m.num_modules(), 17);
  EXPECT_TRUE(m.identical_modules());
  EXPECT_NEAR(m.Reach(), 17.0, 1e-12);
  EXPECT_NEAR(m.base().x(), 0.0, 0.0);
  EXPECT_NEAR(m.base().y(), 0.0, 0.0);
  EXPECT_NEAR(m.base().theta(), 0.0, 0.0);
  const double expected_degrees[5] = {-36, -18, 0, 18, 36};
  for (int i = 0; i < m.num_modules(); ++i) {
    const Module& module = m.module(i);
    ASSERT_EQ(module.states.size(), 5u) << "module " << i;
    EXPECT_NEAR(module.Reach(), 1.0, 1e-12);
    for (int s = 0; s < 5; ++s) {
      const ModuleState& state = module.states[static_cast<size_t>(s)];
      const double angle = expected_degrees[s] * kDegree;
      EXPECT_NEAR(state.transform.theta(), angle, 1e-12);
      // Unit length: the distal origin lies on the unit circle in the joint's direction.
      EXPECT_NEAR(state.transform.x(), std::cos(angle), 1e-12);
      EXPECT_NEAR(state.transform.y(), std::sin(angle), 1e-12);
      // Body: the straight segment from the joint to the distal origin.
      ASSERT_EQ(state.body.size(), 2u);
      EXPECT_NEAR(state.body[0].norm(), 0.0, 1e-15);
      EXPECT_NEAR((state.body[1] - state.transform.translation()).norm(), 0.0, 1e-15);
    }
  }
  EXPECT_EQ(MakePaperManipulator(5).name(), "paper-5");
  EXPECT_THROW(MakePaperManipulator(0), std::invalid_argument);
}

TEST(ForwardKinematicsTest, AllZeroStatesGiveAStraightArm) {
  const Manipulator m = MakePaperManipulator(17);
  const std::vector<int> straight(17, 2);
  const std::vector<Pose2> frames = m.ForwardKinematics(straight);
  ASSERT_EQ(frames.size(), 17u);
  for (int i = 0; i < 17; ++i) {
    EXPECT_NEAR(frames[static_cast<size_t>(i)].x(), i + 1.0, 1e-12);
    EXPECT_NEAR(frames[static_cast<size_t>(i)].y(), 0.0, 1e-12);
    EXPECT_NEAR(frames[static_cast<size_t>(i)].theta(), 0.0, 1e-12);
  }
  const Pose2 end = m.EndEffector(straight);
  EXPECT_NEAR(end.x(), 17.0, 1e-12);
  EXPECT_NEAR(end.y(), 0.0, 1e-12);
  EXPECT_NEAR(end.theta(), 0.0, 1e-12);
}

TEST(ForwardKinematicsTest, AllMaximalStatesCloseTheDecagon) {
  // Ten 36-degree turns make a full circle: frame 10 is back at the base facing +x.
  const Manipulator m = MakePaperManipulator(10);
  const std::vector<Pose2> frames = m.ForwardKinematics(std::vector<int>(10, 4));
  EXPECT_NEAR(frames.back().x(), 0.0, 1e-12);
  EXPECT_NEAR(frames.back().y(), 0.0, 1e-12);
  EXPECT_NEAR(WrapDifference(frames.back().theta()), 0.0, 1e-12);
  // Half way (five turns of 36 degrees) the arm faces -x.
  EXPECT_NEAR(std::abs(frames[4].theta()), test::kPi, 1e-12);
}

TEST(ForwardKinematicsTest, MatchesAngleAccumulationAndMatrixProducts) {
  const Manipulator m = MakePaperManipulator(17);
  std::mt19937 rng(17);
  for (int trial = 0; trial < 200; ++trial) {
    const std::vector<int> states = RandomStates(rng, m);
    const std::vector<Pose2> frames = m.ForwardKinematics(states);
    const std::vector<Frame> expected = ChainFrames(PaperJoints(states));
    ASSERT_EQ(frames.size(), expected.size());
    Eigen::Matrix3d product = Eigen::Matrix3d::Identity();
    for (size_t i = 0; i < frames.size(); ++i) {
      ExpectPoseNear(frames[i], expected[i], 1e-9);
      // Homogeneous matrices of the joint rotation and the unit translation, multiplied out.
      const double a = PaperAngle(states[i]);
      Eigen::Matrix3d joint;
      joint << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
      Eigen::Matrix3d link = Eigen::Matrix3d::Identity();
      link(0, 2) = 1.0;
      product = product * joint * link;
      EXPECT_TRUE(frames[i].matrix().isApprox(product, 1e-9))
          << "trial " << trial << " frame " << i;
    }
    const Pose2 end = m.EndEffector(states);
    ExpectPoseNear(end, expected.back(), 1e-9);
  }
}

TEST(ForwardKinematicsTest, HonoursTheBasePose) {
  const Frame base{1.5, -2.0, 0.75};
  const Manipulator m("shifted", MakePaperManipulator(6).modules(),
                      Pose2(base.x, base.y, base.theta));
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const std::vector<int> states = RandomStates(rng, m);
    const std::vector<Pose2> frames = m.ForwardKinematics(states);
    const std::vector<Frame> expected = ChainFrames(PaperJoints(states), base);
    for (size_t i = 0; i < frames.size(); ++i) ExpectPoseNear(frames[i], expected[i], 1e-9);
  }
}

TEST(ForwardKinematicsTest, MixedModulesMatchAngleAccumulation) {
  const Module five = MakeRevoluteModule(5, 18 * kDegree);
  const Module three = MakeRevoluteModule(3, 30 * kDegree, 0.5);
  const Manipulator m("mixed", {five, three, five, three, three});
  EXPECT_FALSE(m.identical_modules());
  EXPECT_NEAR(m.Reach(), 2 * 1.0 + 3 * 0.5, 1e-12);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const std::vector<int> states = RandomStates(rng, m);
    std::vector<test::Joint> joints;
    for (size_t i = 0; i < states.size(); ++i) {
      const bool is_five = m.module(static_cast<int>(i)).states.size() == 5;
      const double step = is_five ? 18 * kDegree : 30 * kDegree;
      const double middle = is_five ? 2.0 : 1.0;
      joints.push_back({(states[i] - middle) * step, is_five ? 1.0 : 0.5});
    }
    const std::vector<Frame> expected = ChainFrames(joints);
    const std::vector<Pose2> frames = m.ForwardKinematics(states);
    for (size_t i = 0; i < frames.size(); ++i) ExpectPoseNear(frames[i], expected[i], 1e-9);
  }
}

TEST(ValidStatesTest, RejectsWrongSizesAndIndices) {
  const Manipulator m = MakePaperManipulator(17);
  EXPECT_TRUE(m.ValidStates(std::vector<int>(17, 0)));
  EXPECT_TRUE(m.ValidStates(std::vector<int>(17, 4)));
  for (const std::vector<int>& bad :
       {std::vector<int>{}, std::vector<int>(16, 2), std::vector<int>(18, 2)}) {
    EXPECT_FALSE(m.ValidStates(bad)) << "size " << bad.size();
    EXPECT_THROW(m.ForwardKinematics(bad), std::invalid_argument);
    EXPECT_THROW(m.EndEffector(bad), std::invalid_argument);
  }
  for (int bad_index : {-1, 5, 100}) {
    for (int position : {0, 8, 16}) {
      std::vector<int> states(17, 2);
      states[static_cast<size_t>(position)] = bad_index;
      EXPECT_FALSE(m.ValidStates(states)) << bad_index << " at " << position;
      EXPECT_THROW(m.ForwardKinematics(states), std::invalid_argument);
    }
  }
}

TEST(ValidStatesTest, UsesEachModulesOwnStateCount) {
  const Manipulator m("mixed",
                      {MakeRevoluteModule(5, 18 * kDegree), MakeRevoluteModule(3, 30 * kDegree)});
  EXPECT_TRUE(m.ValidStates(std::vector<int>{4, 2}));
  EXPECT_FALSE(m.ValidStates(std::vector<int>{4, 3}));
  EXPECT_FALSE(m.ValidStates(std::vector<int>{5, 0}));
  EXPECT_THROW(m.ForwardKinematics(std::vector<int>{0, 3}), std::invalid_argument);
}

TEST(ManipulatorTest, IdenticalModules) {
  EXPECT_TRUE(MakePaperManipulator(17).identical_modules());
  EXPECT_TRUE(MakePaperManipulator(1).identical_modules());
  const Module a = MakeRevoluteModule(5, 18 * kDegree);
  const Module b = MakeRevoluteModule(3, 30 * kDegree);
  EXPECT_FALSE(Manipulator("mixed", {a, b}).identical_modules());
  EXPECT_FALSE(Manipulator("mixed", {a, a, a, b}).identical_modules());
  // Same state count, different step or length: not identical either.
  EXPECT_FALSE(Manipulator("steps", {a, MakeRevoluteModule(5, 12 * kDegree)}).identical_modules());
  EXPECT_FALSE(
      Manipulator("lengths", {a, MakeRevoluteModule(5, 18 * kDegree, 0.9)}).identical_modules());
  EXPECT_TRUE(Manipulator("copies", {a, MakeRevoluteModule(5, 18 * kDegree)}).identical_modules());
}

TEST(ManipulatorTest, RejectsEmptyChainsAndStatelessModules) {
  EXPECT_THROW(Manipulator("empty", {}), std::invalid_argument);
  EXPECT_THROW(Manipulator("stateless", {MakeRevoluteModule(5, 0.1), Module{}}),
               std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModule(0, 0.1), std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModule(3, 0.1, 0.0), std::invalid_argument);
  EXPECT_THROW(MakeRevoluteModule(3, 0.1, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace densik
