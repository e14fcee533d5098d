// The search's transposition table: nodes are one when depth and frame agree to 1e-9, and a
// full table forgets deep nodes first but never reports one it was not given.
#include "frame_memo.h"

#include <gtest/gtest.h>

#include <numbers>
#include <thread>
#include <vector>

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
  EXPECT_LE(memo.memory_bytes(), 4096U * 32U);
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

// A shared table: two threads insert and look up at once (a search and its helper). Nobody
// finds what no one inserted; what was inserted is found but for the rare slot both threads
// wrote at once (a lost entry costs a search time, never a wrong answer).
TEST(FrameMemoTest, ASharedTableServesTwoThreadsAtOnce) {
  FrameMemo memo(size_t{1} << 16);
  memo.Insert(0, Pose2(0.0, 0.0, 0.0));
  memo.Share();  // to the bound
  EXPECT_EQ(memo.memory_bytes(), (size_t{1} << 16) * 32U);
  auto frame = [](int worker, int i) { return Pose2(0.001 * i, 0.5 * worker, 0.25); };
  std::vector<int> found(2, 0), invented(2, 0);
  std::vector<std::thread> threads;
  for (int w = 0; w < 2; ++w) {
    threads.emplace_back([&, w] {
      for (int i = 0; i < 4000; ++i) {
        memo.Insert(1 + i % 8, frame(w, i));
        found[static_cast<size_t>(w)] += memo.Contains(1 + i % 8, frame(w, i));
        invented[static_cast<size_t>(w)] += memo.Contains(1 + i % 8, frame(w, i + 5000));
        (void)memo.Contains(1 + i % 8, frame(1 - w, i));  // the other's, maybe not yet there
      }
    });
  }
  for (std::thread& t : threads) t.join();
  for (size_t w = 0; w < 2; ++w) {
    EXPECT_GE(found[w], 3990);
    EXPECT_EQ(invented[w], 0);
  }
  EXPECT_TRUE(memo.Contains(0, Pose2(0.0, 0.0, 0.0)));
  int held = 0;
  for (int w = 0; w < 2; ++w)
    for (int i = 0; i < 4000; ++i) held += memo.Contains(1 + i % 8, frame(w, i));
  EXPECT_GE(held, 7980);
}

// Large tables come from a pool with an earlier search's slots still in them: a new table (or
// the same one cleared) finds none of those, and what it inserts itself it finds.
TEST(FrameMemoTest, APooledTableHoldsNothingOfAnEarlierSearch) {
  auto frame = [](int i) { return Pose2(0.003 * i, -0.001 * i, 0.5); };
  {
    FrameMemo first(size_t{1} << 16);
    for (int i = 0; i < 40000; ++i) first.Insert(2 + i % 9, frame(i));
    EXPECT_EQ(first.memory_bytes(), (size_t{1} << 16) * 32U);  // grown past 1 MiB: pooled
    EXPECT_TRUE(first.Contains(2, frame(0)));
    first.Clear();
    EXPECT_FALSE(first.Contains(2, frame(0)));
    first.Share();  // the pooled words again, under a new salt
    for (int i = 0; i < 40000; ++i) ASSERT_FALSE(first.Contains(2 + i % 9, frame(i))) << i;
    for (int i = 0; i < 40000; ++i) first.Insert(2 + i % 9, frame(i));
  }
  FrameMemo second(size_t{1} << 16);
  second.Share();
  int held = 0;
  for (int i = 0; i < 40000; ++i) {
    ASSERT_FALSE(second.Contains(2 + i % 9, frame(i))) << i;
    second.Insert(2 + i % 9, frame(i) * Pose2(0.5, 0.0, 0.0));
    held += second.Contains(2 + i % 9, frame(i) * Pose2(0.5, 0.0, 0.0));
  }
  EXPECT_GT(held, 36000);
}

TEST(FrameMemoTest, FarOrNonFiniteFramesAreNeverRemembered) {
  FrameMemo memo;
  memo.Insert(1, Pose2(1e12, 0.0, 0.0));
  EXPECT_FALSE(memo.Contains(1, Pose2(1e12, 0.0, 0.0)));
  EXPECT_EQ(memo.size(), 0U);
}

}  // namespace
}  // namespace densik::internal
