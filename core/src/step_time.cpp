#include "tumbler/core/step_time.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>

namespace tumbler {
namespace {

// dt = mantissa x 10^exponent with `mantissa` the digits of dt's shortest decimal text.
bool ShortestDecimal(double dt, std::int64_t* mantissa, int* exponent) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, dt, std::chars_format::scientific);
  if (res.ec != std::errc()) return false;
  const std::string s(buf, res.ptr);  // "1e-05", "2.5e-06", "-3.125e+00"
  const std::size_t e = s.find('e');
  if (e == std::string::npos) return false;
  std::string digits;
  int fraction = 0;
  bool after_point = false;
  for (std::size_t i = 0; i < e; ++i) {
    const char c = s[i];
    if (c == '-') {
      digits += c;
    } else if (c == '.') {
      after_point = true;
    } else {
      digits += c;
      if (after_point) ++fraction;
    }
  }
  *mantissa = std::strtoll(digits.c_str(), nullptr, 10);
  *exponent = std::atoi(s.c_str() + e + 1) - fraction;
  return true;
}

// 10^k for k = 0..22: the powers of ten a double holds exactly.
constexpr double kPow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                               1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

}  // namespace

double StepTime(std::int64_t steps, double dt) {
  const double plain = static_cast<double>(steps) * dt;
  if (steps == 0 || !std::isfinite(dt) || dt == 0.0) return plain;
  std::int64_t m = 0;
  int e = 0;
  if (!ShortestDecimal(dt, &m, &e)) return plain;
  constexpr double kExact = 9007199254740992.0;  // 2^53: integers below it are exact doubles
  const long double product = static_cast<long double>(steps) * static_cast<long double>(m);
  if (std::fabs(product) >= kExact) return plain;
  const double whole = static_cast<double>(steps * m);  // exact
  if (e >= 0) {
    if (e > 22) return plain;
    return whole * kPow10[e];  // exact x exact: one rounding
  }
  if (-e > 22) return plain;
  return whole / kPow10[-e];  // exact / exact: the correctly rounded quotient
}

}  // namespace tumbler
