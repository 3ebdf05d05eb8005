#pragma once
// One /meta value (store.h FileMeta::extra): text, or a number. In a file a number is a typed
// scalar HDF5 attribute (float64 or int64) and text a variable-length UTF-8 string, so h5py
// gives a user a float, an int or a str without casting. Files written before numbers were
// typed hold every value as text (e.g. '0.040000000000000001'); Number() and Display() read
// those too.
//
//   meta.extra["dt"] = 1e-5;                    // float64
//   meta.extra["seed"] = 11;                    // int64
//   meta.extra["contact"] = "k_n = 2709 N/m";   // text
//   double dt = meta.extra.at("dt").Number().value_or(0.0);
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

namespace tumbler {

class MetaValue {
 public:
  enum class Kind { kText, kReal, kInteger };

  MetaValue() = default;                                         // empty text
  MetaValue(std::string text) : text_(std::move(text)) {}        // NOLINT: implicit on purpose
  MetaValue(const char* text) : text_(text) {}                   // NOLINT
  MetaValue(double value) : kind_(Kind::kReal), real_(value) {}  // NOLINT
  template <class I, std::enable_if_t<std::is_integral_v<I> && !std::is_same_v<I, bool> && !std::is_same_v<I, char>,
                                      int> = 0>
  MetaValue(I value) {  // NOLINT; an unsigned value beyond int64 is kept as its decimal text
    if constexpr (std::is_unsigned_v<I> && sizeof(I) >= sizeof(std::int64_t)) {
      if (value > static_cast<I>(INT64_MAX)) {
        text_ = std::to_string(value);
        return;
      }
    }
    kind_ = Kind::kInteger;
    integer_ = static_cast<std::int64_t>(value);
  }
  MetaValue(bool) = delete;  // say 0/1 or "true"/"false"

  Kind kind() const { return kind_; }
  bool is_text() const { return kind_ == Kind::kText; }
  bool is_number() const { return kind_ != Kind::kText; }
  const std::string& text() const { return text_; }  // the text ("" for a number)
  double real() const { return real_; }              // kReal only
  std::int64_t integer() const { return integer_; }  // kInteger only

  // Text as stored; a number as the shortest text that reads back to the same value
  // ("0.04", "1e-05", "2400", "nan").
  std::string ToText() const;
  // As ToText, and text that is a number written with 17 significant digits (files written
  // before numbers were typed: "0.040000000000000001") shown as the shortest text too.
  // For people: `tumbler info`, the report.
  std::string Display() const;
  // The number: a real or an integer; or text that is a whole number ("0.04", "11", "nan":
  // files written before numbers were typed). nullopt for other text.
  std::optional<double> Number() const;
  // An integer, or a real / text holding a whole number that fits (e.g. "1440"); else nullopt.
  std::optional<std::int64_t> Integer() const;

  // Same kind and value (reals bitwise, so NaN equals NaN).
  friend bool operator==(const MetaValue& a, const MetaValue& b);
  friend bool operator!=(const MetaValue& a, const MetaValue& b) { return !(a == b); }
  friend std::ostream& operator<<(std::ostream& os, const MetaValue& v);  // ToText()

 private:
  Kind kind_ = Kind::kText;
  std::string text_;
  double real_ = 0.0;
  std::int64_t integer_ = 0;
};

// The shortest decimal text that reads back to exactly `x` (std::to_chars: "0.04", "1e-05").
std::string ShortestText(double x);

}  // namespace tumbler
