// Non-x86 builds: the AVX2 kernel is never selected.
#include <cstdlib>

#include "map_kernel.hpp"

namespace gridwalk::map::detail {
void project_row_avx2(const RowProjection&, int, int, std::uint8_t*) { std::abort(); }
void accumulate_row_avx2(const std::uint8_t*, std::uint32_t*, int) { std::abort(); }
}  // namespace gridwalk::map::detail
