// Whether this test binary is built with AddressSanitizer or ThreadSanitizer (kThread: the
// latter, the slowest). GCC defines __SANITIZE_ADDRESS__ / __SANITIZE_THREAD__, Clang answers
// __has_feature. Both slow the server down several times, so the tests' time bounds scale
// with them. (A namespace of its own: a densik::testing would hide gtest's ::testing from the
// core tests in namespace densik.)
#pragma once

namespace densik::sanitizer {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kActive = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
inline constexpr bool kActive = true;
#else
inline constexpr bool kActive = false;
#endif
#else
inline constexpr bool kActive = false;
#endif

#if defined(__SANITIZE_THREAD__)
inline constexpr bool kThread = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
inline constexpr bool kThread = true;
#else
inline constexpr bool kThread = false;
#endif
#else
inline constexpr bool kThread = false;
#endif

/// `factor` under a sanitizer, 1 otherwise: for scaling a time bound.
inline constexpr double Slowdown(double factor) { return kActive ? factor : 1.0; }

}  // namespace densik::sanitizer
