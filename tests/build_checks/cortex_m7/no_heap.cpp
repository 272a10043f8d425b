// No heap in the core: every allocation entry point of the C and C++ runtimes is defined here
// as a call to a function that exists nowhere. With --gc-sections an unused definition is
// dropped with its reference; one that the program reaches (directly or through a library
// function) keeps it, and the link fails with "undefined reference to
// `zenith_heap_is_forbidden_in_the_core'". Defining them here also keeps newlib's allocator
// (and its _sbrk) out of the image.
#include <cstddef>
#include <new>

extern "C" {
[[noreturn]] void zenith_heap_is_forbidden_in_the_core();

void* malloc(std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* calloc(std::size_t, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* realloc(void*, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void free(void*) { zenith_heap_is_forbidden_in_the_core(); }
void* memalign(std::size_t, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* aligned_alloc(std::size_t, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
int posix_memalign(void**, std::size_t, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
// newlib's reentrant forms, which its own functions (stdio, strdup, ...) call directly.
struct _reent;
void* _malloc_r(_reent*, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* _calloc_r(_reent*, std::size_t, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* _realloc_r(_reent*, void*, std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void _free_r(_reent*, void*) { zenith_heap_is_forbidden_in_the_core(); }
void* _sbrk(int) { zenith_heap_is_forbidden_in_the_core(); }
// Exceptions allocate their objects on the heap.
void* __cxa_allocate_exception(std::size_t) noexcept { zenith_heap_is_forbidden_in_the_core(); }
}

void* operator new(std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* operator new[](std::size_t) { zenith_heap_is_forbidden_in_the_core(); }
void* operator new(std::size_t, const std::nothrow_t&) noexcept {
  zenith_heap_is_forbidden_in_the_core();
}
void* operator new[](std::size_t, const std::nothrow_t&) noexcept {
  zenith_heap_is_forbidden_in_the_core();
}
void* operator new(std::size_t, std::align_val_t) { zenith_heap_is_forbidden_in_the_core(); }
void* operator new[](std::size_t, std::align_val_t) { zenith_heap_is_forbidden_in_the_core(); }
void operator delete(void*) noexcept { zenith_heap_is_forbidden_in_the_core(); }
void operator delete[](void*) noexcept { zenith_heap_is_forbidden_in_the_core(); }
void operator delete(void*, std::size_t) noexcept { zenith_heap_is_forbidden_in_the_core(); }
void operator delete[](void*, std::size_t) noexcept { zenith_heap_is_forbidden_in_the_core(); }
void operator delete(void*, std::align_val_t) noexcept { zenith_heap_is_forbidden_in_the_core(); }
void operator delete[](void*, std::align_val_t) noexcept { zenith_heap_is_forbidden_in_the_core(); }
