// The soundness check of the TSan stage (tests/tsan/CMakeLists.txt, label tsan-canary): a gRPC
// callback server and its client in one process, with tests/tsan/grpc_annotations.cc and the
// stage's TSAN_OPTIONS and suppressions, as every server and client test runs.
//
//   densik_tsan_canary race    two concurrent Check calls, handled on two gRPC threads, both
//                              increment a member of the service without a lock: TSan must
//                              report the data race, at CanaryService::RecordCall
//   densik_tsan_canary locked  the same with the increment under a std::mutex: TSan must report
//                              nothing (no false report anywhere on the gRPC path either)
//
// If the annotations ordered more than gRPC really orders (say, every handler after every
// earlier one), the race would go unreported and the race case would fail. Each handler waits
// for the other to arrive before it answers, on relaxed atomics, which give TSan no ordering:
// so the two increments are unordered for TSan unless the mutex orders them, however gRPC
// schedules its threads, and the handlers provably overlap in time (both are inside Check at
// once, on different threads, which the program checks).
#include <grpcpp/grpcpp.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"

namespace {

using grpc::health::v1::Health;
using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;
using namespace std::chrono_literals;

class CanaryService final : public Health::CallbackService {
 public:
  explicit CanaryService(bool locked) : locked_(locked) {}

  grpc::ServerUnaryReactor* Check(grpc::CallbackServerContext* context,
                                  const HealthCheckRequest* /*request*/,
                                  HealthCheckResponse* response) override {
    RecordCall();
    const int slot = arrived_.fetch_add(1, std::memory_order_relaxed);
    if (slot < 2) threads_[slot].store(static_cast<long>(syscall(SYS_gettid)));
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (arrived_.load(std::memory_order_relaxed) < 2 &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::yield();
    }
    response->set_status(HealthCheckResponse::SERVING);
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    reactor->Finish(arrived_.load(std::memory_order_relaxed) >= 2
                        ? grpc::Status::OK
                        : grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED,
                                       "the other call never reached its handler"));
    return reactor;
  }

  long thread(int k) const { return threads_[k].load(); }

 private:
  // The access under test: a densik-style handler updating service state.
  __attribute__((noinline)) void RecordCall() {
    if (locked_) {
      std::lock_guard lock(mutex_);
      ++calls_;
    } else {
      ++calls_;
    }
  }

  const bool locked_;
  std::mutex mutex_;
  int calls_ = 0;
  std::atomic<int> arrived_{0};
  std::atomic<long> threads_[2] = {0, 0};
};

int Run(bool locked) {
  CanaryService service(locked);
  int port = 0;
  grpc::ServerBuilder builder;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::fprintf(stderr, "canary: the server did not start\n");
    return 1;
  }
  auto channel =
      grpc::CreateChannel("127.0.0.1:" + std::to_string(port), grpc::InsecureChannelCredentials());
  auto stub = Health::NewStub(channel);

  // Two blocking calls from two client threads, at once.
  std::vector<grpc::Status> statuses(2);
  {
    std::vector<std::thread> clients;
    for (int k = 0; k < 2; ++k) {
      clients.emplace_back([&, k] {
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + 60s);
        HealthCheckRequest request;
        HealthCheckResponse response;
        statuses[static_cast<size_t>(k)] = stub->Check(&context, request, &response);
      });
    }
    for (std::thread& t : clients) t.join();
  }
  // Two more through the client's callback API, for the path coverage of the locked case.
  {
    std::mutex mutex;
    std::condition_variable done;
    int pending = 2;
    grpc::ClientContext contexts[2];
    HealthCheckRequest request;
    HealthCheckResponse responses[2];
    for (int k = 0; k < 2; ++k) {
      contexts[k].set_deadline(std::chrono::system_clock::now() + 60s);
      stub->async()->Check(&contexts[k], &request, &responses[k], [&](grpc::Status status) {
        std::lock_guard lock(mutex);
        statuses.push_back(std::move(status));
        if (--pending == 0) done.notify_one();
      });
    }
    std::unique_lock lock(mutex);
    done.wait(lock, [&] { return pending == 0; });
  }
  server->Shutdown(std::chrono::system_clock::now() + 5s);

  int failed = 0;
  for (const grpc::Status& s : statuses) {
    if (!s.ok()) {
      std::fprintf(stderr, "canary: a call failed: %s\n", s.error_message().c_str());
      failed = 1;
    }
  }
  std::printf("canary: the two racing handlers ran on threads %ld and %ld\n", service.thread(0),
              service.thread(1));
  if (service.thread(0) == service.thread(1)) {
    std::fprintf(stderr, "canary: both handlers ran on one thread\n");
    failed = 1;
  }
  return failed;
}

}  // namespace

int main(int argc, char** argv) {
  const char* options = std::getenv("TSAN_OPTIONS");
  if (options == nullptr || std::strstr(options, "suppressions=") == nullptr) {
    std::fprintf(stderr,
                 "canary: TSAN_OPTIONS must name the stage's suppressions file (run it as "
                 "scripts/test.sh stage 3 does)\n");
    return 1;
  }
  if (argc != 2 || (std::strcmp(argv[1], "race") != 0 && std::strcmp(argv[1], "locked") != 0)) {
    std::fprintf(stderr, "usage: densik_tsan_canary race|locked\n");
    return 2;
  }
  return Run(std::strcmp(argv[1], "locked") == 0);
}
