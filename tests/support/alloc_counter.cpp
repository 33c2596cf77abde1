// Interposes malloc/calloc/realloc for the whole test process (an executable's
// definitions take precedence over libc's, also for calls from libddsc and
// libstdc++) and forwards to glibc's implementations. No libc header is included:
// glibc declares these functions with an exception specification of its own.
#include "alloc_counter.hpp"

#include <cstddef>

namespace {
// Plain thread_local PODs: no constructor, so no allocation on first access.
thread_local bool t_counting = false;
thread_local std::uint64_t t_count = 0;
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
// Under AddressSanitizer (the asan preset) malloc is ASan's: count through its malloc hook
// (called for malloc, calloc, realloc and operator new) instead of interposing.
// From <sanitizer/allocator_interface.h> (shipped with clang, not with g++; libasan has it).
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void on_malloc(const volatile void*, std::size_t) {
  if (t_counting)
    ++t_count;
}
void on_free(const volatile void*) {}
[[maybe_unused]] const int installed = __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
}  // namespace
#else
extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t count, std::size_t n);
void* __libc_realloc(void* p, std::size_t n);
}

extern "C" {
void* malloc(std::size_t n) {
  if (t_counting)
    ++t_count;
  return __libc_malloc(n);
}
void* calloc(std::size_t count, std::size_t n) {
  if (t_counting)
    ++t_count;
  return __libc_calloc(count, n);
}
void* realloc(void* p, std::size_t n) {
  if (t_counting)
    ++t_count;
  return __libc_realloc(p, n);
}
}
#endif

namespace armada::test {

allocation_counter::allocation_counter() noexcept {
  t_count = 0;
  t_counting = true;
}

allocation_counter::~allocation_counter() { t_counting = false; }

std::uint64_t allocation_counter::count() const noexcept { return t_count; }

}  // namespace armada::test
