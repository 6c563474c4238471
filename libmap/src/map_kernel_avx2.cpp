// Compiled with -mavx2 and called only after cpu_has_avx2_fma().
#include "map_kernel.hpp"
#define PROJECT_ROW project_row_avx2
#define ACCUMULATE_ROW accumulate_row_avx2
#include "map_kernel_impl.inc"
