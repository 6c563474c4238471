#pragma once
/// @file
/// Rows of an image split into `threads` contiguous bands, each run on its own thread (the
/// calling thread takes the first). The bands do not depend on the machine, so that work whose
/// rows are independent gives the same result for any thread count.

#include <algorithm>
#include <thread>
#include <vector>

namespace gridwalk {

/// Calls `rows(begin, end)` for bands covering [0, height).
template <typename F>
void parallel_rows(int height, int threads, const F& rows) {
  const int n = std::max(1, std::min(threads, height));
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(rows, height * t / n, height * (t + 1) / n);
  rows(0, height / n);
  for (std::thread& t : pool) t.join();
}

}  // namespace gridwalk
