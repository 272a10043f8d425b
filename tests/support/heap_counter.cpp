#include "tests/support/heap_counter.h"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> g_allocations{0};
// Where the probes go, so that the optimiser cannot elide them.
void* volatile g_probe = nullptr;
}  // namespace

// The wrapped C allocation functions (the link options of zenith_test_heap_counter).
extern "C" {
void* __real_malloc(std::size_t bytes);
void* __real_calloc(std::size_t count, std::size_t bytes);
void* __real_realloc(void* pointer, std::size_t bytes);
void* __real_aligned_alloc(std::size_t alignment, std::size_t bytes);
int __real_posix_memalign(void** out, std::size_t alignment, std::size_t bytes);
void* __wrap_malloc(std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_malloc(bytes);
}
void* __wrap_calloc(std::size_t count, std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_calloc(count, bytes);
}
void* __wrap_realloc(void* pointer, std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_realloc(pointer, bytes);
}
void* __wrap_aligned_alloc(std::size_t alignment, std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_aligned_alloc(alignment, bytes);
}
int __wrap_posix_memalign(void** out, std::size_t alignment, std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_posix_memalign(out, alignment, bytes);
}
}

namespace zenith::test_heap {

std::size_t allocation_count() { return g_allocations.load(std::memory_order_relaxed); }

bool counts_allocations() {
  const std::size_t before = allocation_count();
  g_probe = new char[64];
  delete[] static_cast<char*>(g_probe);
  g_probe = std::malloc(64);
  std::free(g_probe);
  return allocation_count() - before == 2;
}

}  // namespace zenith::test_heap

// The replaced operator new takes its blocks from the real malloc (or aligned_alloc), so free
// is the match of every form of operator delete.
namespace {
void* counted_new(std::size_t bytes) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_malloc(bytes == 0 ? 1 : bytes);
}
void* counted_aligned_new(std::size_t bytes, std::align_val_t align) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto alignment = static_cast<std::size_t>(align);
  const std::size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  return __real_aligned_alloc(alignment, rounded == 0 ? alignment : rounded);
}
}  // namespace

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t bytes) {
  if (void* p = counted_new(bytes)) return p;
  std::abort();
}
void* operator new[](std::size_t bytes) { return operator new(bytes); }
void* operator new(std::size_t bytes, const std::nothrow_t&) noexcept { return counted_new(bytes); }
void* operator new[](std::size_t bytes, const std::nothrow_t&) noexcept {
  return counted_new(bytes);
}
void* operator new(std::size_t bytes, std::align_val_t align) {
  if (void* p = counted_aligned_new(bytes, align)) return p;
  std::abort();
}
void* operator new[](std::size_t bytes, std::align_val_t align) {
  return operator new(bytes, align);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
