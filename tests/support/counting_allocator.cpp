// SPDX-License-Identifier: BSD-3-Clause
// The replacement heap entry points of counting_allocator.hpp: each one counts (when armed) and forwards to
// glibc's own implementation.
#include "counting_allocator.hpp"

#include <cstdlib>
#include <new>

namespace svfc::test {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_armed{false};
}  // namespace svfc::test

namespace {
void note() {
  if (svfc::test::g_armed.load(std::memory_order_relaxed))
    svfc::test::g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* operator new(std::size_t n) {
  note();
  void* p = __libc_malloc(n ? n : 1);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
