// Whether this test binary is built with AddressSanitizer or ThreadSanitizer (GCC defines
// __SANITIZE_ADDRESS__ / __SANITIZE_THREAD__, Clang answers __has_feature). Both slow the
// server down several times, so the tests' time bounds scale with them.
#pragma once

namespace densik::testing {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kUnderSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
inline constexpr bool kUnderSanitizer = true;
#else
inline constexpr bool kUnderSanitizer = false;
#endif
#else
inline constexpr bool kUnderSanitizer = false;
#endif

/// `factor` under a sanitizer, 1 otherwise: for scaling a time bound.
inline constexpr double SanitizerSlowdown(double factor) { return kUnderSanitizer ? factor : 1.0; }

}  // namespace densik::testing
