// The single-core peak of this build on this machine, measured: independent fused
// multiply-adds on the widest vectors the compiler targets (-march=native: AVX-512 or AVX2),
// enough of them in flight to hide the FMA latency. It is the ceiling a gradient step's
// matrix products are compared with.
#pragma once

#include <chrono>

namespace tcrl::bench {

inline double measured_fma_peak_flops(double seconds = 0.3) {
#if defined(__AVX512F__)
  constexpr int kLanes = 16;
#elif defined(__AVX__)
  constexpr int kLanes = 8;
#else
  constexpr int kLanes = 4;
#endif
  typedef float Vec __attribute__((vector_size(kLanes * sizeof(float))));
  constexpr int kChains = 12;  // > latency x FMA units on current x86 cores
  Vec acc[kChains], x, y;
  for (int j = 0; j < kLanes; ++j) {
    x[j] = 0.999f;
    y[j] = 1e-4f;
  }
  for (int i = 0; i < kChains; ++i) acc[i] = y * float(i);
  constexpr long kBlock = 1 << 20;
  long blocks = 0;
  const auto t0 = std::chrono::steady_clock::now();
  double elapsed = 0;
  do {
    for (long n = 0; n < kBlock; ++n) {
      for (int i = 0; i < kChains; ++i) acc[i] = acc[i] * x + y;
      asm volatile("" : "+x"(x));  // keeps the loop from being folded away
    }
    ++blocks;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } while (elapsed < seconds);
  float sink = 0;
  for (int i = 0; i < kChains; ++i) sink += acc[i][0];
  asm volatile("" : : "x"(sink));
  return double(blocks) * kBlock * kChains * kLanes * 2 / elapsed;
}

}  // namespace tcrl::bench
