// Counts the heap allocations of a test binary, so that a test can prove a steady-state path
// allocates nothing in every build type (Eigen's own no-malloc check is an eigen_assert, which
// NDEBUG removes from the Release presets). Linking the CMake target zenith_test_heap_counter
// replaces the global operator new (every form) and wraps malloc, calloc, realloc,
// aligned_alloc and posix_memalign (linker --wrap) for all code linked statically into the
// binary: the project's libraries, Eigen (header-only, so inside them) and the test itself.
// Allocations inside shared libraries (libc, libstdc++ internals other than operator new) are
// not seen. Works under ASan (the wrapped calls go on to ASan's allocator) and under qemu.
#pragma once

#include <cstddef>

namespace zenith::test_heap {

// Allocations counted since the program started (all threads).
std::size_t allocation_count();

// Whether the counter sees one operator new and one malloc made here (the replacement and the
// wrap are linked in): a test asserts this before trusting an unchanged count.
bool counts_allocations();

}  // namespace zenith::test_heap
