// ThreadSanitizer builds only (tests/tsan/CMakeLists.txt): creates spdlog's registry before
// main(), on the main thread, before any other thread exists.
//
// The registry is a function-local static inside libspdlog, which is not built with TSan: a
// thread that finds it already initialized takes the guard's fast path, an atomic load TSan
// does not see, and so has no ordering with the thread that constructed it; its first read of
// the default logger (inline header code in densik, instrumented) was reported as a race with
// the construction (stage 3, ToolsTest.LoadtestEveryMethodWithoutErrors: two gRPC threads
// logging a failed call). Constructed here, it is ordered before every thread's creation.
#include <spdlog/spdlog.h>

namespace {

const bool kRegistryCreated = [] {
  spdlog::default_logger_raw();
  return true;
}();

}  // namespace
