// The contact laws on four contacts per instruction (AVX2). The one source of the engine compiled
// with -mavx2 (sim/CMakeLists.txt, without FMA: each lane gives the bits of plain doubles); the
// pair loop calls it only where the processor has AVX2. It instantiates the laws for Double4
// alone, so no code for plain doubles built here can stand in for the baseline build's.
#include "pair_loop.h"
#include "simd_pack_avx.h"

namespace tumbler::sim::detail {

template <class Normal, class Tangential>
int EvaluateBatchAvx2(ContactBatch& b, const typename Normal::Params* np, const typename Tangential::Params* tp,
                      double dt) {
  int q = 0;
  for (; q + 3 < b.n; q += 4) {
    const int k = b.kind[q];
    if (b.kind[q + 1] != k || b.kind[q + 2] != k || b.kind[q + 3] != k) break;
    EvaluateLanes<Normal, Tangential, simd::Double4>(b, q, np[k], tp[k], dt);
  }
  return q;
}

#define TUMBLER_AVX2_LAWS(N, T) \
  template int EvaluateBatchAvx2<N, T>(ContactBatch&, const N::Params*, const T::Params*, double);
TUMBLER_AVX2_LAWS(LinearSpringDashpot, Frictionless)
TUMBLER_AVX2_LAWS(LinearSpringDashpot, CundallStrackSpring)
TUMBLER_AVX2_LAWS(LinearSpringDashpot, SlipDirectionSpring)
#undef TUMBLER_AVX2_LAWS

}  // namespace tumbler::sim::detail
