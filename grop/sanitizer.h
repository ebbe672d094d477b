// Which sanitizers this translation unit is built with, for code that must behave differently
// under them. GCC defines __SANITIZE_ADDRESS__ and __SANITIZE_THREAD__; clang answers
// __has_feature instead.
//   GROP_ASAN: AddressSanitizer (LeakSanitizer's hook in torch_module.cc).
//   GROP_SANITIZER_MALLOC: a sanitizer that replaces malloc, so glibc's mallopt settings
//     (grop/allocator.h) do not apply.
#pragma once

#if defined(__SANITIZE_ADDRESS__)
#define GROP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GROP_ASAN 1
#endif
#endif

#if defined(GROP_ASAN) || defined(__SANITIZE_THREAD__)
#define GROP_SANITIZER_MALLOC 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define GROP_SANITIZER_MALLOC 1
#endif
#endif
