#include "thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace densik::server {
namespace {

TEST(ThreadPoolTest, HasAtLeastOneThread) {
  EXPECT_EQ(ThreadPool(3).size(), 3);
  EXPECT_EQ(ThreadPool(0).size(), 1);
  EXPECT_EQ(ThreadPool(-2).size(), 1);
}

TEST(ThreadPoolTest, RunsEveryTaskOnItsWorkers) {
  std::atomic<int> runs{0};
  std::atomic<int> on_caller{0};
  const std::thread::id caller = std::this_thread::get_id();
  {
    ThreadPool pool(3);
    for (int k = 0; k < 1000; ++k) {
      pool.Submit([&] {
        if (std::this_thread::get_id() == caller) ++on_caller;
        ++runs;
      });
    }
  }  // the destructor stops the pool after the queue drains
  EXPECT_EQ(runs.load(), 1000);
  EXPECT_EQ(on_caller.load(), 0);
}

TEST(ThreadPoolTest, OneThreadRunsTasksInSubmissionOrder) {
  std::vector<int> order;
  ThreadPool pool(1);
  for (int k = 0; k < 100; ++k) pool.Submit([&order, k] { order.push_back(k); });
  pool.Stop();
  ASSERT_EQ(order.size(), 100u);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(order[static_cast<size_t>(k)], k);
}

TEST(ThreadPoolTest, StopRunsTheTasksStillQueued) {
  ThreadPool pool(1);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> started;
  pool.Submit([&] {
    started.set_value();
    released.wait();
  });
  started.get_future().wait();  // the only worker is busy: the next tasks wait in the queue
  std::atomic<int> runs{0};
  for (int k = 0; k < 10; ++k) pool.Submit([&] { ++runs; });
  std::thread stopper([&] { pool.Stop(); });
  release.set_value();
  stopper.join();
  EXPECT_EQ(runs.load(), 10);
}

TEST(ThreadPoolTest, AfterStopATaskRunsOnTheCallingThread) {
  ThreadPool pool(2);
  pool.Stop();
  pool.Stop();  // idempotent
  std::thread::id ran_on;
  pool.Submit([&] { ran_on = std::this_thread::get_id(); });
  EXPECT_EQ(ran_on, std::this_thread::get_id());
}

TEST(ThreadPoolTest, WorkersRunTasksConcurrently) {
  // Two tasks that each wait for the other to start finish only on two threads at once.
  ThreadPool pool(2);
  std::promise<void> first_started;
  std::promise<void> second_started;
  std::future<void> first_seen = first_started.get_future();
  std::future<void> second_seen = second_started.get_future();
  std::atomic<int> met{0};
  pool.Submit([&] {
    first_started.set_value();
    if (second_seen.wait_for(std::chrono::seconds(30)) == std::future_status::ready) ++met;
  });
  pool.Submit([&] {
    second_started.set_value();
    if (first_seen.wait_for(std::chrono::seconds(30)) == std::future_status::ready) ++met;
  });
  pool.Stop();
  EXPECT_EQ(met.load(), 2);
}

}  // namespace
}  // namespace densik::server
