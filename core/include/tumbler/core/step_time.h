#pragma once
// The time of an engine step: steps x dt as the decimal product a reader expects, not a sum of
// dt's. dt is taken as the decimal it reads as (its shortest text: 1e-05 for the double
// nearest 1e-5), so 300000 steps of 1e-05 s are exactly 3 s (the double 3.0), and a time
// read back from a file compares equal to the literal a user types (t == 3.0).
#include <cstdint>

namespace tumbler {

// The double nearest to steps x (dt's shortest decimal). When that product has more than
// 2^53 digits in its mantissa (dt itself not short, e.g. 1.0000000000000002e-05), the
// correctly rounded product steps x dt of the doubles.
double StepTime(std::int64_t steps, double dt);

}  // namespace tumbler
