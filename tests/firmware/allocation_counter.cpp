// Linked into zenithd_heap_count (zenithd's own main.cpp): defines the C allocation functions
// in the executable, which the dynamic linker then binds for every library of the process too
// (libstdc++'s operator new, libusb, cfitsio), and forwards them to glibc's allocator. At exit
// the number of allocations of the whole run goes to stderr as "heap allocations: N", for
// zenithd_heap_frames.sh to compare between runs of N and 2N frames. Not for ASan builds (ASan
// owns these functions).
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdio>

extern "C" {
void* __libc_malloc(std::size_t bytes);
void* __libc_calloc(std::size_t count, std::size_t bytes);
void* __libc_realloc(void* pointer, std::size_t bytes);
void* __libc_memalign(std::size_t alignment, std::size_t bytes);
void __libc_free(void* pointer);
}

namespace {

std::atomic<long> g_allocations{0};

__attribute__((destructor)) void report_allocations() {
  char line[64];
  const int length =
      std::snprintf(line, sizeof line, "heap allocations: %ld\n", g_allocations.load());
  if (length > 0) (void)::write(STDERR_FILENO, line, static_cast<std::size_t>(length));
}

}  // namespace

extern "C" {
void* malloc(std::size_t bytes) {
  ++g_allocations;
  return __libc_malloc(bytes);
}
void* calloc(std::size_t count, std::size_t bytes) {
  ++g_allocations;
  return __libc_calloc(count, bytes);
}
void* realloc(void* pointer, std::size_t bytes) {
  ++g_allocations;
  return __libc_realloc(pointer, bytes);
}
void* memalign(std::size_t alignment, std::size_t bytes) {
  ++g_allocations;
  return __libc_memalign(alignment, bytes);
}
void* aligned_alloc(std::size_t alignment, std::size_t bytes) {
  ++g_allocations;
  return __libc_memalign(alignment, bytes);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t bytes) {
  ++g_allocations;
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* pointer = __libc_memalign(alignment, bytes);
  if (pointer == nullptr) return ENOMEM;
  *out = pointer;
  return 0;
}
void free(void* pointer) { __libc_free(pointer); }
}
