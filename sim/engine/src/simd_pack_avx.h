#pragma once
// Four doubles in one AVX register (internal to the engine; include ONLY from pair_kernel_avx2.cpp,
// the one source compiled with -mavx2): the number type the contact laws are instantiated with
// to evaluate four contacts at once where the processor has AVX2. Each lane's operation is the
// IEEE operation (no FMA: the same bits as on plain doubles).
#include <immintrin.h>

#include "simd_pack.h"  // the operations every pack derives from its own

namespace tumbler::sim::simd {

struct Mask4 {
  __m256d m;
};

struct Double4 {
  __m256d v;
  Double4() = default;
  Double4(__m256d x) : v(x) {}
  Double4(double x) : v(_mm256_set1_pd(x)) {}  // NOLINT: broadcast, as a scalar in an expression
  static constexpr int kLanes = 4;
  static Double4 Load(const double* p) { return {_mm256_loadu_pd(p)}; }
  void Store(double* p) const { _mm256_storeu_pd(p, v); }
};

inline Double4 operator+(Double4 a, Double4 b) { return {_mm256_add_pd(a.v, b.v)}; }
inline Double4 operator-(Double4 a, Double4 b) { return {_mm256_sub_pd(a.v, b.v)}; }
inline Double4 operator*(Double4 a, Double4 b) { return {_mm256_mul_pd(a.v, b.v)}; }
inline Double4 operator/(Double4 a, Double4 b) { return {_mm256_div_pd(a.v, b.v)}; }
inline Double4 operator-(Double4 a) { return {_mm256_xor_pd(a.v, _mm256_set1_pd(-0.0))}; }
inline Mask4 operator>(Double4 a, Double4 b) { return {_mm256_cmp_pd(a.v, b.v, _CMP_GT_OQ)}; }

inline Double4 Select(Mask4 m, Double4 a, Double4 b) { return {_mm256_blendv_pd(b.v, a.v, m.m)}; }
inline Double4 Sqrt(Double4 a) { return {_mm256_sqrt_pd(a.v)}; }
inline Double4 Abs(Double4 a) { return {_mm256_andnot_pd(_mm256_set1_pd(-0.0), a.v)}; }
inline Double4 Min(Double4 a, Double4 b) { return {_mm256_min_pd(a.v, b.v)}; }

}  // namespace tumbler::sim::simd
