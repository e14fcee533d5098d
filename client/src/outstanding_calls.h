// The asynchronous calls of one Client that have started and whose state is not yet freed:
// ~Client waits for none.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace densik::detail {

class OutstandingCalls {
 public:
  // Counts one call for as long as it lives.
  class Token {
   public:
    explicit Token(OutstandingCalls& owner) : owner_(owner) { owner_.Add(); }
    ~Token() { owner_.Remove(); }
    Token(const Token&) = delete;
    Token& operator=(const Token&) = delete;

   private:
    OutstandingCalls& owner_;
  };

  void WaitForNone() {
    std::unique_lock lock(mutex_);
    none_.wait(lock, [this] { return count_ == 0; });
  }

 private:
  void Add() {
    std::lock_guard lock(mutex_);
    ++count_;
  }
  void Remove() {
    // Notified under the lock: the waiter (~Client) destroys this object once it sees zero.
    std::lock_guard lock(mutex_);
    if (--count_ == 0) none_.notify_all();
  }

  std::mutex mutex_;
  std::condition_variable none_;
  int64_t count_ = 0;
};

}  // namespace densik::detail
