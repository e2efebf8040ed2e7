// SPDX-License-Identifier: BSD-3-Clause
// Counts every heap allocation while armed: tests/support/counting_allocator.cpp replaces malloc, calloc,
// realloc and the global operator new/delete of the test executable that links it (so such a suite is its
// own executable, and is not built under the sanitizers, which own malloc). A suite arms the counter around
// the code that must not allocate and asserts allocations() == 0; it proves the counter works by arming it
// around one deliberate allocation first.
#pragma once

#include <atomic>

namespace svfc::test {

/// Allocations seen while armed (any heap entry point), since the last reset.
extern std::atomic<long> g_allocations;
/// Count allocations only while true.
extern std::atomic<bool> g_armed;

}  // namespace svfc::test
