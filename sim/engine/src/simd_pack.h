#pragma once
// Two doubles in one SSE2 register (internal to the engine): the value type the contact laws
// (contact_laws.h, templates over their number type) are instantiated with to evaluate two
// contacts at once in the pair loop. Every operation is the IEEE operation of each lane, so a
// lane gives the same bits as the law evaluated on plain doubles. SSE2 is part of x86-64.
#include <emmintrin.h>

namespace tumbler::sim::simd {

struct Mask2 {
  __m128d m;
};

struct Double2 {
  __m128d v;
  Double2() = default;
  Double2(__m128d x) : v(x) {}
  Double2(double x) : v(_mm_set1_pd(x)) {}  // NOLINT: broadcast, as a scalar in an expression
  static constexpr int kLanes = 2;
  static Double2 Load(const double* p) { return {_mm_loadu_pd(p)}; }
  void Store(double* p) const { _mm_storeu_pd(p, v); }
};

inline Double2 operator+(Double2 a, Double2 b) { return {_mm_add_pd(a.v, b.v)}; }
inline Double2 operator-(Double2 a, Double2 b) { return {_mm_sub_pd(a.v, b.v)}; }
inline Double2 operator*(Double2 a, Double2 b) { return {_mm_mul_pd(a.v, b.v)}; }
inline Double2 operator/(Double2 a, Double2 b) { return {_mm_div_pd(a.v, b.v)}; }
inline Double2 operator-(Double2 a) { return {_mm_xor_pd(a.v, _mm_set1_pd(-0.0))}; }
inline Mask2 operator>(Double2 a, Double2 b) { return {_mm_cmpgt_pd(a.v, b.v)}; }

inline Double2 Select(Mask2 m, Double2 a, Double2 b) {
  return {_mm_or_pd(_mm_and_pd(m.m, a.v), _mm_andnot_pd(m.m, b.v))};
}
inline Double2 Sqrt(Double2 a) { return {_mm_sqrt_pd(a.v)}; }
inline Double2 Abs(Double2 a) { return {_mm_andnot_pd(_mm_set1_pd(-0.0), a.v)}; }
// fmin of each lane for numbers (lanes holding NaN are never selected by the laws)
inline Double2 Min(Double2 a, Double2 b) { return {_mm_min_pd(a.v, b.v)}; }

// What every pack (Double2 here, Double4 in simd_pack_avx.h) gets from its own operations: a
// plain double on either side of an operator is broadcast, += and -=, and the lane loads and
// stores of the pair loop.
template <class P>
concept Pack = requires {
  P::kLanes;
};

template <Pack P>
P operator+(double a, P b) {
  return P(a) + b;
}
template <Pack P>
P operator-(double a, P b) {
  return P(a) - b;
}
template <Pack P>
P operator*(double a, P b) {
  return P(a) * b;
}
template <Pack P>
P operator/(double a, P b) {
  return P(a) / b;
}
template <Pack P>
P operator+(P a, double b) {
  return a + P(b);
}
template <Pack P>
P operator-(P a, double b) {
  return a - P(b);
}
template <Pack P>
P operator*(P a, double b) {
  return a * P(b);
}
template <Pack P>
P operator/(P a, double b) {
  return a / P(b);
}
template <Pack P>
P& operator+=(P& a, P b) {
  return a = a + b;
}
template <Pack P>
P& operator-=(P& a, P b) {
  return a = a - b;
}
template <Pack P>
auto operator>(P a, double b) {
  return a > P(b);
}
template <Pack P>
P LoadLanes(const double* p, P) {
  return P::Load(p);
}
template <Pack P>
void StoreLanes(double* p, P v) {
  v.Store(p);
}

}  // namespace tumbler::sim::simd
