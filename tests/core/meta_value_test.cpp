// /meta values (meta_value.h): numbers print as the shortest text that reads back exactly, text
// stays text, and the text of files written before numbers were typed reads as numbers.
#include "tumbler/core/meta_value.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace tumbler {
namespace {

TEST(MetaValue, NumbersPrintAsTheShortestTextThatReadsBack) {
  EXPECT_EQ(MetaValue(0.04).ToText(), "0.04");
  EXPECT_EQ(MetaValue(1e-5).ToText(), "1e-05");
  EXPECT_EQ(MetaValue(0.1 + 0.2).ToText(), "0.30000000000000004");  // not 0.3: that is another double
  EXPECT_EQ(MetaValue(2400).ToText(), "2400");
  EXPECT_EQ(MetaValue(std::nan("")).ToText(), "nan");
  EXPECT_EQ(MetaValue("sphere").ToText(), "sphere");
  // Reads back exactly, for many doubles (strtod of the text is the same double).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-30, 30);
  for (int i = 0; i < 20000; ++i) {
    const double x = std::pow(10.0, u(rng)) * (i % 2 ? 1 : -1);
    const std::string s = MetaValue(x).ToText();
    ASSERT_EQ(std::strtod(s.c_str(), nullptr), x) << s;
    ASSERT_LE(s.size(), fmt::format("{:.17g}", x).size()) << s;
  }
}

TEST(MetaValue, OldTextReadsAsANumberAndDisplaysShort) {
  const MetaValue old("0.040000000000000001");  // how tumbler 0.1.0 wrote 0.04
  EXPECT_TRUE(old.is_text());
  EXPECT_EQ(old.Number(), 0.04);
  EXPECT_EQ(old.Display(), "0.04");
  EXPECT_EQ(MetaValue("0.10999999999999005").Display(), "0.10999999999999005");  // a real 17-digit value
  EXPECT_EQ(MetaValue("1.0000000000000001e-05").Display(), "1e-05");
  EXPECT_EQ(MetaValue("11000").Integer(), 11000);
  EXPECT_EQ(MetaValue("0.5").Integer(), std::nullopt);
  EXPECT_EQ(MetaValue("0.30").Display(), "0.30");  // not 17-digit output: left as typed
  EXPECT_EQ(MetaValue("clip.mp4").Number(), std::nullopt);
  EXPECT_EQ(MetaValue(" 1").Number(), std::nullopt);
  EXPECT_EQ(MetaValue("").Number(), std::nullopt);
}

TEST(MetaValue, KindsCompareAndUnsignedBeyondInt64StaysExact) {
  EXPECT_EQ(MetaValue(3), MetaValue(std::int64_t{3}));
  EXPECT_NE(MetaValue(3), MetaValue(3.0));
  EXPECT_NE(MetaValue(3), MetaValue("3"));
  EXPECT_EQ(MetaValue(std::nan("")), MetaValue(std::nan("")));
  const MetaValue big(std::numeric_limits<std::uint64_t>::max());
  EXPECT_TRUE(big.is_text());
  EXPECT_EQ(big.ToText(), "18446744073709551615");
  EXPECT_EQ(MetaValue(std::uint64_t{42}).kind(), MetaValue::Kind::kInteger);
}

}  // namespace
}  // namespace tumbler
