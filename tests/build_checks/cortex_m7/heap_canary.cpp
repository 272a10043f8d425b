// Linked into zenith_m7_heap_canary only: a static constructor (kept by the linker script's
// KEEP(.init_array)) that allocates, which must make that link fail (check_heap_forbidden.sh).
#include <vector>

namespace {

int* volatile g_sink = nullptr;

__attribute__((constructor)) void allocate_at_start_up() {
  static std::vector<int> values;
  values.push_back(1);
  g_sink = values.data();
}

}  // namespace
