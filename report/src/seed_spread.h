#pragma once
// The seed-spread null of a comparison (compare.h SeedSpread): replica - simulation next to
// simulation - experiment, per family the chance ratio, and the verdicts with the null.
#include "tumbler/report/compare.h"

namespace tumbler::report::detail {

// From c.simulation, c.replicas and the experiment-simulation comparisons already in c (bins,
// band); sets c->spread and every agree_null (= agree when there is no replica).
void ApplySeedSpread(Comparison* c);

}  // namespace tumbler::report::detail
