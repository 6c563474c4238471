#include "map_kernel.hpp"
#define PROJECT_ROW project_row_generic
#define ACCUMULATE_ROW accumulate_row_generic
#include "map_kernel_impl.inc"

namespace gridwalk::map::detail {
bool cpu_has_avx2_fma() {
#if defined(__x86_64__) || defined(__i386__)
  return __builtin_cpu_supports("avx2");
#else
  return false;
#endif
}
}  // namespace gridwalk::map::detail
