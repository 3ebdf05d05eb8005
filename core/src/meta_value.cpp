#include "tumbler/core/meta_value.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ostream>

#include <fmt/format.h>

namespace tumbler {
namespace {

// The whole of `s` as a number (strtod: decimal, exponent, "nan", "inf"); nullopt otherwise.
std::optional<double> ParseWhole(const std::string& s) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s.front()))) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

}  // namespace

std::string ShortestText(double x) {
  if (std::isnan(x)) return "nan";
  // std::to_chars without a format: the fewest digits that read back, written in fixed or
  // scientific notation, whichever is shorter ("0.04", "1e-05", "36886288885918480").
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return res.ec == std::errc() ? std::string(buf, res.ptr) : fmt::format("{}", x);
}

std::string MetaValue::ToText() const {
  switch (kind_) {
    case Kind::kReal:
      return ShortestText(real_);
    case Kind::kInteger:
      return fmt::format("{}", integer_);
    default:
      return text_;
  }
}

std::string MetaValue::Display() const {
  if (kind_ != Kind::kText) return ToText();
  const std::optional<double> v = ParseWhole(text_);
  if (v && fmt::format("{:.17g}", *v) == text_) return ShortestText(*v);
  return text_;
}

std::optional<double> MetaValue::Number() const {
  switch (kind_) {
    case Kind::kReal:
      return real_;
    case Kind::kInteger:
      return static_cast<double>(integer_);
    default:
      return ParseWhole(text_);
  }
}

std::optional<std::int64_t> MetaValue::Integer() const {
  if (kind_ == Kind::kInteger) return integer_;
  const std::optional<double> v = Number();
  if (!v || !std::isfinite(*v) || std::trunc(*v) != *v || std::abs(*v) > 9.007199254740992e15) return std::nullopt;
  return static_cast<std::int64_t>(*v);
}

bool operator==(const MetaValue& a, const MetaValue& b) {
  if (a.kind_ != b.kind_) return false;
  switch (a.kind_) {
    case MetaValue::Kind::kReal:
      return std::memcmp(&a.real_, &b.real_, sizeof(double)) == 0;
    case MetaValue::Kind::kInteger:
      return a.integer_ == b.integer_;
    default:
      return a.text_ == b.text_;
  }
}

std::ostream& operator<<(std::ostream& os, const MetaValue& v) { return os << v.ToText(); }

}  // namespace tumbler
