# ThreadSanitizer builds only (DENSIK_SANITIZE=thread, scripts/test.sh stage 3).
#
# densik_tsan_grpc: grpc_annotations.cc, which makes the synchronization of the uninstrumented
# gRPC and Abseil libraries visible to TSan, and spdlog_registry.cc, which creates spdlog's
# registry before any thread. densik_tsan_annotate_tree, at the end of this file, links it into
# every executable that links the gRPC-based densik libraries (densik_tsan_annotate below).
find_package(gRPC CONFIG REQUIRED)

find_package(spdlog CONFIG REQUIRED)

add_library(densik_tsan_grpc OBJECT grpc_annotations.cc spdlog_registry.cc)
target_link_libraries(densik_tsan_grpc PUBLIC gRPC::grpc++ spdlog::spdlog)

function(densik_tsan_annotate target)
  target_link_libraries(${target} PRIVATE densik_tsan_grpc)
  # The annotations replace library functions for the libraries' own calls, which the dynamic
  # linker resolves to the executable only if the executable exports them.
  foreach(symbol
      _ZN4absl*5Mutex*Lock*
      _ZN4absl*5Mutex*Unlock*
      _ZN4absl*5Mutex8LockWhen*
      _ZN4absl*5Mutex5Await*
      _ZN4absl*7CondVar*Wait*
      _Z16grpc_cq_begin_op*
      _Z14grpc_cq_end_op*
      _ZN4grpc8internal18ServerCallbackCall*
      _ZN4grpc6Server23UnrefWithPossibleNotifyEv
      _ZN4grpc6Server18UnrefAndWaitLockedEv
      grpc_completion_queue_next
      grpc_completion_queue_pluck)
    target_link_options(${target} PRIVATE "LINKER:--export-dynamic-symbol=${symbol}")
  endforeach()
endfunction()

# The canary (canary.cc): TSan must report the deliberate race and nothing in the locked case.
# The race case passes on the report at the racing member's access (the first and, with
# halt_on_error=1, only report); the locked case fails on any report.
add_executable(densik_tsan_canary canary.cc)
target_link_libraries(densik_tsan_canary PRIVATE densik::proto)
add_test(NAME tsan-canary.race COMMAND densik_tsan_canary race)
set_tests_properties(tsan-canary.race PROPERTIES TIMEOUT 120 LABELS tsan-canary
  PASS_REGULAR_EXPRESSION "WARNING: ThreadSanitizer: data race[^#]*#0 [^\n]*RecordCall")
add_test(NAME tsan-canary.locked COMMAND densik_tsan_canary locked)
set_tests_properties(tsan-canary.locked PROPERTIES TIMEOUT 120 LABELS tsan-canary
  FAIL_REGULAR_EXPRESSION "ThreadSanitizer")

# Annotates every executable of a directory tree that links the gRPC-based densik libraries.
function(densik_tsan_annotate_tree dir)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(target IN LISTS targets)
    get_target_property(type ${target} TYPE)
    get_target_property(libs ${target} LINK_LIBRARIES)
    if(type STREQUAL "EXECUTABLE" AND libs MATCHES "densik::(proto|wire|service|client)|densik_fuzz_support")
      densik_tsan_annotate(${target})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(subdir IN LISTS subdirs)
    densik_tsan_annotate_tree(${subdir})
  endforeach()
endfunction()
densik_tsan_annotate_tree(${PROJECT_SOURCE_DIR})
