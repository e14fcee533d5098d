// ThreadSanitizer builds only (DENSIK_SANITIZE=thread): makes the synchronization inside
// Debian's uninstrumented gRPC and Abseil visible to TSan, so that the server and client test
// suites can run under TSan without suppressing reports in code that densik compiles.
//
// Linked into every executable of the TSan build that uses gRPC (tests/tsan/CMakeLists.txt).
// An executable comes first in the dynamic linker's lookup scope, so the definitions below
// replace the ones in the shared libraries for every call that goes through the PLT, and
// libgrpc, libgrpc++, libgpr and Abseil itself call these functions through their PLTs (none
// is built with -Bsymbolic or -fno-semantic-interposition; `objdump -R` lists a JUMP_SLOT
// relocation for each). Each definition forwards to the library's own (dlsym(RTLD_NEXT)) and
// tells TSan about the happens-before edge that the call establishes:
//
// - absl::Mutex (which gpr_mu and grpc_core::Mutex wrap): acquire after Lock / TryLock /
//   ReaderLock / LockWhen, release before Unlock / ReaderUnlock, release and reacquire around
//   CondVar::Wait* and Mutex::Await. Readers release into a second sync object (the mutex
//   address + 1) that only writers acquire, as TSan's own reader-writer locks do, so that two
//   readers are not ordered by the lock.
// - The completion queue: grpc_cq_begin_op (called by the thread that starts an operation,
//   e.g. in grpc_call_start_batch, before the operation is handed on) releases on the tag;
//   grpc_cq_end_op (called by the thread that completes it) acquires on the tag and releases
//   again; grpc_completion_queue_next / _pluck acquire on the tag they return. The callback
//   API runs a tag's functor either on the completing thread or on a thread that the
//   completing one hands it to under an absl::Mutex (gRPC's executor), both covered.
// - The callback server's reference counts (grpc::internal::ServerCallbackCall, header code
//   and so instrumented where densik's reactors use it, but also decremented inside libgrpc++
//   when a call is cancelled): ScheduleOnDone, which runs OnDone once the count of outstanding
//   reactions has dropped to zero, acquires on that counter, and CallOnCancel, run once the
//   cancellation conditions have dropped to zero, acquires on theirs; the OnCancel reaction that
//   libgrpc++ runs on an executor thread is followed there by an uninstrumented decrement, so
//   CallOnCancel hands libgrpc++ a relay reactor whose OnCancel runs the real one and then
//   releases on the counter, as the instrumented decrement would.
// - grpc::Server's count of outstanding work (each callback call's end unrefs it, in libgrpc++
//   after the reactor's OnDone; Shutdown/the destructor wait for it in UnrefAndWaitLocked):
//   UnrefWithPossibleNotify releases on the server, UnrefAndWaitLocked acquires after waiting,
//   so that an OnDone is ordered before what follows the server's destruction.
//
// Every edge added here is one that gRPC really provides (an operation cannot complete before
// it was started, nor be returned before it completed; a mutex orders its critical sections),
// and each carries only the history of the thread up to the call, a subset of what a
// TSan-instrumented gRPC would carry. So this adds no ordering that a fully instrumented build
// would not have, and a race between two densik accesses that gRPC does not order is still
// reported: tests/tsan/canary.cc checks exactly that.
//
// If a name below is not found (another gRPC or Abseil version), the process aborts with a
// message instead of running without the annotations; so it does if an executable did not
// export these definitions (then the libraries would still call their own).

#include <absl/base/options.h>
#include <absl/status/status.h>
#include <absl/synchronization/mutex.h>
#include <absl/time/time.h>
#include <dlfcn.h>
#include <grpc/grpc.h>
#include <grpcpp/server.h>
#include <grpcpp/support/server_callback.h>
#include <sanitizer/tsan_interface.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>

// Internal to gRPC core (src/core/lib/surface/completion_queue.h, not installed) but exported
// from libgrpc with C++ linkage; these declarations mangle to the same names.
struct grpc_cq_completion;
bool grpc_cq_begin_op(grpc_completion_queue* cq, void* tag);
void grpc_cq_end_op(grpc_completion_queue* cq, void* tag, absl::Status error,
                    void (*done)(void* done_arg, grpc_cq_completion* storage), void* done_arg,
                    grpc_cq_completion* storage, bool internal);

namespace {

#define DENSIK_TSAN_STR2(x) #x
#define DENSIK_TSAN_STR(x) DENSIK_TSAN_STR2(x)

// The mangled name of absl::<inline namespace>::<rest>.
std::string AbslName(const char* rest) {
  const std::string ns = DENSIK_TSAN_STR(ABSL_OPTION_INLINE_NAMESPACE_NAME);
  return "_ZN4absl" + std::to_string(ns.size()) + ns + rest;
}

void* Next(const std::string& name) {
  void* f = dlsym(RTLD_NEXT, name.c_str());
  if (f == nullptr) {
    std::fprintf(stderr, "densik tsan annotations: %s not found in the loaded libraries\n",
                 name.c_str());
    std::abort();
  }
  return f;
}

template <typename Fn>
Fn NextAbsl(const char* rest) {
  return reinterpret_cast<Fn>(Next(AbslName(rest)));
}

std::string EndOpName() {
  return "_Z14grpc_cq_end_opP21grpc_completion_queuePvN4absl" +
         AbslName("6StatusEPFvS1_P18grpc_cq_completionES1_S6_b").substr(8);
}

constexpr const char* kUnrefWithPossibleNotify = "_ZN4grpc6Server23UnrefWithPossibleNotifyEv";
constexpr const char* kUnrefAndWaitLocked = "_ZN4grpc6Server18UnrefAndWaitLockedEv";
constexpr const char* kScheduleOnDone = "_ZN4grpc8internal18ServerCallbackCall14ScheduleOnDoneEb";
constexpr const char* kCallOnCancel =
    "_ZN4grpc8internal18ServerCallbackCall12CallOnCancelEPNS0_13ServerReactorE";

// Readers release here, writers acquire here too (see the header comment).
void* ReaderSync(const void* mu) { return const_cast<char*>(static_cast<const char*>(mu)) + 1; }

void AcquireExclusive(void* mu) {
  __tsan_acquire(mu);
  __tsan_acquire(ReaderSync(mu));
}

using MutexFn = void (*)(absl::Mutex*);
using MutexTryFn = bool (*)(absl::Mutex*);
using MutexCondFn = void (*)(absl::Mutex*, const absl::Condition&);

// Checked once at start-up: every definition below must be the one the process uses.
__attribute__((constructor)) void CheckInterposed() {
  const std::string names[] = {AbslName("5Mutex4LockEv"),
                               AbslName("5Mutex6UnlockEv"),
                               AbslName("7CondVar4WaitEPNS0_5MutexE"),
                               "_Z16grpc_cq_begin_opP21grpc_completion_queuePv",
                               EndOpName(),
                               "grpc_completion_queue_next",
                               "grpc_completion_queue_pluck",
                               kScheduleOnDone,
                               kCallOnCancel,
                               kUnrefWithPossibleNotify,
                               kUnrefAndWaitLocked};
  for (const std::string& name : names) {
    void* next = dlsym(RTLD_NEXT, name.c_str());
    if (next == nullptr) {
      std::fprintf(stderr, "densik tsan annotations: %s not found in the loaded libraries\n",
                   name.c_str());
      std::abort();
    }
    if (dlsym(RTLD_DEFAULT, name.c_str()) == next) {
      std::fprintf(stderr,
                   "densik tsan annotations: %s is not interposed (the executable does not "
                   "export it)\n",
                   name.c_str());
      std::abort();
    }
  }
}

}  // namespace

namespace absl {
ABSL_NAMESPACE_BEGIN

void Mutex::Lock() {
  static const auto real = NextAbsl<MutexFn>("5Mutex4LockEv");
  real(this);
  AcquireExclusive(this);
}

void Mutex::Unlock() {
  static const auto real = NextAbsl<MutexFn>("5Mutex6UnlockEv");
  __tsan_release(this);
  real(this);
}

bool Mutex::TryLock() {
  static const auto real = NextAbsl<MutexTryFn>("5Mutex7TryLockEv");
  const bool locked = real(this);
  if (locked) AcquireExclusive(this);
  return locked;
}

void Mutex::ReaderLock() {
  static const auto real = NextAbsl<MutexFn>("5Mutex10ReaderLockEv");
  real(this);
  __tsan_acquire(this);
}

void Mutex::ReaderUnlock() {
  static const auto real = NextAbsl<MutexFn>("5Mutex12ReaderUnlockEv");
  __tsan_release(ReaderSync(this));
  real(this);
}

bool Mutex::ReaderTryLock() {
  static const auto real = NextAbsl<MutexTryFn>("5Mutex13ReaderTryLockEv");
  const bool locked = real(this);
  if (locked) __tsan_acquire(this);
  return locked;
}

void Mutex::LockWhen(const Condition& cond) {
  static const auto real = NextAbsl<MutexCondFn>("5Mutex8LockWhenERKNS0_9ConditionE");
  real(this, cond);
  AcquireExclusive(this);
}

void Mutex::Await(const Condition& cond) {
  static const auto real = NextAbsl<MutexCondFn>("5Mutex5AwaitERKNS0_9ConditionE");
  __tsan_release(this);
  real(this, cond);
  AcquireExclusive(this);
}

void CondVar::Wait(Mutex* mu) {
  static const auto real = NextAbsl<void (*)(CondVar*, Mutex*)>("7CondVar4WaitEPNS0_5MutexE");
  __tsan_release(mu);
  real(this, mu);
  AcquireExclusive(mu);
}

bool CondVar::WaitWithTimeout(Mutex* mu, Duration timeout) {
  static const auto real = NextAbsl<bool (*)(CondVar*, Mutex*, Duration)>(
      "7CondVar15WaitWithTimeoutEPNS0_5MutexENS0_8DurationE");
  __tsan_release(mu);
  const bool timed_out = real(this, mu, timeout);
  AcquireExclusive(mu);
  return timed_out;
}

bool CondVar::WaitWithDeadline(Mutex* mu, Time deadline) {
  static const auto real = NextAbsl<bool (*)(CondVar*, Mutex*, Time)>(
      "7CondVar16WaitWithDeadlineEPNS0_5MutexENS0_4TimeE");
  __tsan_release(mu);
  const bool timed_out = real(this, mu, deadline);
  AcquireExclusive(mu);
  return timed_out;
}

ABSL_NAMESPACE_END
}  // namespace absl

namespace grpc::internal {

namespace {

// Runs a reactor's OnCancel for libgrpc++ and then releases on the call's count of outstanding
// reactions, which libgrpc++ decrements next without TSan seeing it (see the header comment).
class CancelRelay final : public ServerReactor {
 public:
  CancelRelay(ServerReactor* reactor, void* outstanding)
      : reactor_(reactor), outstanding_(outstanding) {}
  void OnCancel() override {
    reactor_->OnCancel();
    __tsan_release(outstanding_);
    delete this;
  }
  void OnDone() override {}  // libgrpc++ calls only OnCancel and InternalInlineable
  bool InternalInlineable() override { return reactor_->InternalInlineable(); }

 private:
  ServerReactor* const reactor_;
  void* const outstanding_;
};

}  // namespace

void ServerCallbackCall::ScheduleOnDone(bool inline_ondone) {
  static const auto real =
      reinterpret_cast<void (*)(ServerCallbackCall*, bool)>(Next(kScheduleOnDone));
  __tsan_acquire(&callbacks_outstanding_);
  real(this, inline_ondone);
}

void ServerCallbackCall::CallOnCancel(ServerReactor* reactor) {
  static const auto real =
      reinterpret_cast<void (*)(ServerCallbackCall*, ServerReactor*)>(Next(kCallOnCancel));
  __tsan_acquire(&on_cancel_conditions_remaining_);
  real(this, new CancelRelay(reactor, &callbacks_outstanding_));
}

}  // namespace grpc::internal

namespace grpc {

void Server::UnrefWithPossibleNotify() {
  static const auto real = reinterpret_cast<void (*)(Server*)>(Next(kUnrefWithPossibleNotify));
  __tsan_release(this);
  real(this);
}

void Server::UnrefAndWaitLocked() {
  static const auto real = reinterpret_cast<void (*)(Server*)>(Next(kUnrefAndWaitLocked));
  real(this);
  __tsan_acquire(this);
}

}  // namespace grpc

bool grpc_cq_begin_op(grpc_completion_queue* cq, void* tag) {
  static const auto real = reinterpret_cast<bool (*)(grpc_completion_queue*, void*)>(
      Next("_Z16grpc_cq_begin_opP21grpc_completion_queuePv"));
  __tsan_release(tag);
  return real(cq, tag);
}

void grpc_cq_end_op(grpc_completion_queue* cq, void* tag, absl::Status error,
                    void (*done)(void* done_arg, grpc_cq_completion* storage), void* done_arg,
                    grpc_cq_completion* storage, bool internal) {
  using Fn = void (*)(grpc_completion_queue*, void*, absl::Status,
                      void (*)(void*, grpc_cq_completion*), void*, grpc_cq_completion*, bool);
  static const auto real = reinterpret_cast<Fn>(Next(EndOpName()));
  __tsan_acquire(tag);
  __tsan_release(tag);
  real(cq, tag, std::move(error), done, done_arg, storage, internal);
}

grpc_event grpc_completion_queue_next(grpc_completion_queue* cq, gpr_timespec deadline,
                                      void* reserved) {
  static const auto real =
      reinterpret_cast<grpc_event (*)(grpc_completion_queue*, gpr_timespec, void*)>(
          Next("grpc_completion_queue_next"));
  const grpc_event event = real(cq, deadline, reserved);
  if (event.type == GRPC_OP_COMPLETE) __tsan_acquire(event.tag);
  return event;
}

grpc_event grpc_completion_queue_pluck(grpc_completion_queue* cq, void* tag, gpr_timespec deadline,
                                       void* reserved) {
  static const auto real =
      reinterpret_cast<grpc_event (*)(grpc_completion_queue*, void*, gpr_timespec, void*)>(
          Next("grpc_completion_queue_pluck"));
  const grpc_event event = real(cq, tag, deadline, reserved);
  if (event.type == GRPC_OP_COMPLETE) __tsan_acquire(event.tag);
  return event;
}
