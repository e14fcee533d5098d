// A fixed set of worker threads running queued tasks (SolveBatch's parallelism).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace densik::server {

/// Runs tasks on `size` threads in submission order. Tasks must not throw. Stop() (or the
/// destructor) runs every task already queued, then joins the threads.
class ThreadPool {
 public:
  /// @param size number of threads (>= 1).
  explicit ThreadPool(int size);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  /// Queues a task. After Stop() the task runs on the calling thread instead.
  void Submit(std::function<void()> task);
  /// Finishes the queued tasks and joins the threads. Idempotent.
  void Stop();
  int size() const { return static_cast<int>(threads_.size()); }

 private:
  void Work();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace densik::server
