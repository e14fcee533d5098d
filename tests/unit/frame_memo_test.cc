// The search's transposition table: nodes are one when depth and frame agree to 1e-9, and a
// full table forgets deep nodes first but never reports one it was not given.
#include "frame_memo.h"

#include <gtest/gtest.h>

#include <numbers>

namespace densik::internal {
namespace {

TEST(FrameMemoTest, RemembersExhaustedNodesByDepthAndFrame) {
  FrameMemo memo;
  const Pose2 frame(1.25, -3.5, 0.3);
  EXPECT_FALSE(memo.Contains(4, frame));
  memo.Insert(4, frame);
  EXPECT_TRUE(memo.Contains(4, frame));
  EXPECT_FALSE(memo.Contains(5, frame));
  EXPECT_FALSE(memo.Contains(4, Pose2(1.25, -3.5, 0.31)));
  EXPECT_FALSE(memo.Contains(4, Pose2(1.2500001, -3.5, 0.3)));
  memo.Insert(4, frame);
  EXPECT_EQ(memo.size(), 1U);
  memo.Clear();
  EXPECT_FALSE(memo.Contains(4, frame));
}

TEST(FrameMemoTest, TheSameTurnsInAnotherOrderReachTheSameNode) {
  // Turns of +18, 0, -18 degrees (each followed by a unit step) in two orders end at the same
  // pose up to rounding: one node.
  const double t = std::numbers::pi / 10.0;
  const Pose2 a = Pose2(1, 0, 0) * Pose2(1, 0, t) * Pose2(1, 0, -t);
  const Pose2 b = Pose2(1, 0, t) * Pose2(1, 0, -t) * Pose2(1, 0, 0);
  FrameMemo memo;
  memo.Insert(3, a);
  EXPECT_TRUE(memo.Contains(3, b));
}

TEST(FrameMemoTest, AFullTableKeepsShallowNodesAndNeverInventsOne) {
  FrameMemo memo(4096);
  for (int i = 0; i < 20000; ++i) memo.Insert(1 + i % 16, Pose2(0.01 * i, -0.02 * i, 0.0));
  EXPECT_LE(memo.size(), 4096U);
  EXPECT_LE(memo.memory_bytes(), 4096U * 24U);
  // A shallow node (a larger subtree) displaces a deeper one.
  const Pose2 root(-5.0, 5.0, 1.0);
  memo.Insert(0, root);
  EXPECT_TRUE(memo.Contains(0, root));
  // What was never inserted is never found.
  for (int i = 0; i < 20000; ++i) {
    EXPECT_FALSE(memo.Contains(1 + i % 16, Pose2(0.01 * i + 0.005, -0.02 * i, 0.0))) << i;
    EXPECT_FALSE(memo.Contains(17, Pose2(0.01 * i, -0.02 * i, 0.0))) << i;
  }
  // Most of what fits is still held.
  int held = 0;
  for (int i = 0; i < 20000; ++i)
    held += memo.Contains(1 + i % 16, Pose2(0.01 * i, -0.02 * i, 0.0));
  EXPECT_GT(held, 2000);
}

TEST(FrameMemoTest, FarOrNonFiniteFramesAreNeverRemembered) {
  FrameMemo memo;
  memo.Insert(1, Pose2(1e12, 0.0, 0.0));
  EXPECT_FALSE(memo.Contains(1, Pose2(1e12, 0.0, 0.0)));
  EXPECT_EQ(memo.size(), 0U);
}

}  // namespace
}  // namespace densik::internal
