// Non-x86 builds: the AVX2 kernel does not exist and is never selected (cpu_has_avx2() is false).
#include <cstdlib>

#include "sad_kernel.hpp"

namespace gridwalk::stereo::detail {

void sad_rows_avx2(const KernelImages&, const KernelGeometry&, int, int, const KernelOutput&,
                   KernelScratch*) {
  std::abort();
}

}  // namespace gridwalk::stereo::detail
