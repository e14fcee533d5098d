// SolveStream's follow mode on its own: what a stream remembers and what it fills in.
#include "stream_follow.h"

#include <vector>

#include <gtest/gtest.h>

namespace densik::server {
namespace {

v1::SolveResponse Answer(std::vector<int> states, bool converged,
                         v1::TransitionStatus status = v1::TRANSITION_STATUS_UNSPECIFIED) {
  v1::SolveResponse r;
  for (int s : states) r.add_states(s);
  r.set_converged(converged);
  r.set_transition_status(status);
  return r;
}

std::vector<int> Present(const v1::SolveRequest& r) {
  return {r.current_states().begin(), r.current_states().end()};
}

TEST(StreamFollowTest, FollowsConvergedAnswersOnceARequestAsksForIt) {
  StreamFollow follow;
  v1::SolveRequest plain;
  follow.Apply(&plain);
  follow.Record(Answer({1, 2, 3}, true));  // not following yet: nothing remembered
  v1::SolveRequest first;
  first.set_follow(true);
  follow.Apply(&first);
  EXPECT_TRUE(Present(first).empty());
  follow.Record(Answer({2, 2, 2}, true));
  follow.Record(Answer({0, 0, 0}, false));  // not converged: the arm stays
  v1::SolveRequest next;
  follow.Apply(&next);
  EXPECT_EQ(Present(next), (std::vector<int>{2, 2, 2}));
  v1::SolveRequest own;  // a request that names its own states keeps them
  own.add_current_states(4);
  follow.Apply(&own);
  EXPECT_EQ(Present(own), (std::vector<int>{4}));
}

TEST(StreamFollowTest, AnAnswerWithoutASafeOrderLeavesTheArmWhereItIs) {
  StreamFollow follow;
  v1::SolveRequest first;
  first.set_follow(true);
  follow.Apply(&first);
  follow.Record(Answer({1, 1}, true, v1::TRANSITION_SAFE));
  follow.Record(Answer({3, 3}, true, v1::TRANSITION_NONE));
  follow.Record(Answer({4, 4}, true, v1::TRANSITION_UNDECIDED));
  v1::SolveRequest next;
  follow.Apply(&next);
  EXPECT_EQ(Present(next), (std::vector<int>{1, 1}));
}

}  // namespace
}  // namespace densik::server
