// Counts calls of the global operator new in the hal test binary (heap_counter.cpp replaces
// it), so that tests can prove a steady-state loop allocates nothing.
#pragma once

#include <cstddef>

namespace zenith::hal {

std::size_t heap_allocation_count();

}  // namespace zenith::hal
