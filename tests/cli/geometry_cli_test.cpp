// `tumbler geometry` end to end, against truths computed here (not through tumbler's code):
// the sphere's level from the spherical-cap volume, the double cone's from horizontal slicing
// with the z-integral done analytically; profile values from their definitions.
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"

namespace {

using tumbler::testing::LineCount;
using tumbler::testing::RunCli;
constexpr double kPi = std::numbers::pi;

std::string N(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

double Bisect(const std::function<double(double)>& g, double lo, double hi) {
  for (int i = 0; i < 200 && hi - lo > 1e-15 * (std::abs(lo) + std::abs(hi)); ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double CapVolume(double R, double h) {
  const double H = R + h;
  return kPi * H * H * (3.0 * R - H) / 3.0;
}

// Double cone (R = De/2, rp = Dp/2, half width W): horizontal cross-section area at height y,
// S(y) = 4 integral_0^zmax sqrt(r^2 - y^2) dz with r = R - k z (antiderivative in r), then
// V(h) = integral_{-R}^{h} S dy by Simpson after y = -R cos t, split at y = +-rp.
double ConeSection(double R, double rp, double W, double y) {
  const double ay = std::abs(y);
  if (ay >= R) return 0.0;
  const double k = (R - rp) / W;
  const double zmax = std::min(W, (R - ay) / k);
  const double rmin = std::max(ay, R - k * zmax);
  auto F = [y](double r) {
    const double s = std::sqrt(std::max(0.0, r * r - y * y));
    return 0.5 * r * s - 0.5 * y * y * std::log(r + s);
  };
  return 4.0 / k * (F(R) - F(rmin));
}

double ConeVolume(double R, double rp, double W, double h) {
  h = std::min(h, R);
  auto integrand = [&](double t) { return ConeSection(R, rp, W, -R * std::cos(t)) * R * std::sin(t); };
  std::vector<double> cuts = {0.0};
  for (double yk : {-rp, rp}) {
    if (yk < h) cuts.push_back(std::acos(-yk / R));
  }
  cuts.push_back(std::acos(-h / R));
  double v = 0.0;
  const int n = 2000;
  for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
    const double a = cuts[p], b = cuts[p + 1], dt = (b - a) / n;
    double s = integrand(a) + integrand(b);
    for (int i = 1; i < n; ++i) s += integrand(a + i * dt) * (i % 2 == 1 ? 4.0 : 2.0);
    v += s * dt / 3.0;
  }
  return v;
}

nlohmann::json RunJson(const std::string& args) {
  const auto r = RunCli(args + " --json");
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  return nlohmann::json::parse(r.out);
}

// Checks the profile against the definitions, given the true level and r(z).
void CheckProfile(const nlohmann::json& j, double h, double w, const std::function<double(double)>& radius, double R,
                  std::size_t points, const std::string& what) {
  const auto& profile = j.at("profile");
  ASSERT_EQ(profile.size(), points) << what;
  for (std::size_t i = 0; i < points; ++i) {
    const auto& p = profile[i];
    const double z = p.at("z").get<double>();
    EXPECT_NEAR(z, -w + 2 * w * static_cast<double>(i) / static_cast<double>(points - 1), 1e-4 * R) << what;
    const double r = radius(z);
    // At half fill (h = 0) tau/T = 1/2 along the whole surface, also in the limit r -> 0.
    const double q = std::abs(h) < 1e-12 * R ? 0.0 : std::clamp(h / r, -1.0, 1.0);
    EXPECT_NEAR(p.at("tau_over_T").get<double>(), 0.5 + std::asin(q) / kPi, 1e-4) << what << " z " << z;
    const double L = r > std::abs(h) ? 2 * std::sqrt(r * r - h * h) : 0.0;
    EXPECT_NEAR(p.at("flowing_length").get<double>(), L, 1e-4 * R) << what << " z " << z;
  }
}

TEST(GeometryCli, SphereAgreesWithSphericalCapTo1e4OfR) {
  const double D = 0.14, R = D / 2;
  std::vector<double> fills;
  for (int k = 1; k <= 19; ++k) fills.push_back(0.05 * k);
  fills.push_back(0.97);
  for (double f : fills) {
    const auto j = RunJson("geometry --shape sphere --diameter " + N(D) + " --fill " + N(f) + " --points 9");
    const double truth = Bisect([&](double h) { return CapVolume(R, h) / (4.0 / 3.0 * kPi * R * R * R) - f; }, -R, R);
    const double w = std::sqrt(R * R - truth * truth);
    EXPECT_NEAR(j.at("level").get<double>(), truth, 1e-4 * R) << "f " << f;
    EXPECT_NEAR(j.at("half_width").get<double>(), w, 1e-4 * R) << "f " << f;
    CheckProfile(
        j, truth, w, [&](double z) { return std::sqrt(std::max(0.0, R * R - z * z)); }, R, 9, "sphere f " + N(f));
  }
}

TEST(GeometryCli, DoubleConesAgreeWithHorizontalSlicing) {
  struct Case {
    double De, Dp, width;
  };
  for (const Case& c : {Case{0.08, 0.025, 0.15}, Case{0.10, 0.025, 0.15}, Case{0.12, 0.025, 0.15},
                        Case{0.14, 0.025, 0.15}, Case{0.14, 0.065, 0.15}}) {
    const double R = c.De / 2, rp = c.Dp / 2, W = c.width / 2;
    const double total = ConeVolume(R, rp, W, R);
    for (double f : {0.05, 0.3, 0.5, 0.97}) {
      const auto j = RunJson("geometry --shape double-cone --equator-diameter " + N(c.De) + " --pole-diameter " +
                             N(c.Dp) + " --width " + N(c.width) + " --fill " + N(f) + " --points 7");
      const double truth = Bisect([&](double h) { return ConeVolume(R, rp, W, h) / total - f; }, -R, R);
      const double w = std::abs(truth) <= rp ? W : W * (R - std::abs(truth)) / (R - rp);
      const std::string what = "De " + N(c.De) + " Dp " + N(c.Dp) + " f " + N(f);
      EXPECT_NEAR(j.at("level").get<double>(), truth, 1e-4 * R) << what;
      EXPECT_NEAR(j.at("half_width").get<double>(), w, 1e-4 * R) << what;
      EXPECT_NEAR(j.at("wall_slope_deg").get<double>(), std::atan((c.De - c.Dp) / c.width) * 180 / kPi, 1e-9);
      CheckProfile(
          j, truth, w, [&](double z) { return R - (R - rp) * std::abs(z) / W; }, R, 7, what);
    }
  }
}

TEST(GeometryCli, HumanOutputAndHelpState) {
  const auto r = RunCli("geometry --shape sphere --diameter 0.14 --fill 0.3");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("level h ="), std::string::npos) << r.out;
  const auto help = RunCli("geometry --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("TOTAL axial width 2W"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("from -w to +w"), std::string::npos) << help.out;
}

TEST(GeometryCli, BadValuesGiveOneLineAndExitCode2) {
  for (const std::string& args :
       {std::string("geometry --shape sphere --diameter 0.14 --fill 1.5"),
        std::string("geometry --shape sphere --diameter -0.14 --fill 0.3"),
        std::string("geometry --shape sphere --fill 0.3"),
        std::string("geometry --shape cube --diameter 0.1 --fill 0.3"),
        std::string("geometry --shape double-cone --equator-diameter 0.1 --pole-diameter 0.12 --width 0.15 --fill 0.3"),
        std::string("geometry --shape double-cone --equator-diameter 0.1 --pole-diameter 0.02 --fill 0.3"),
        std::string("geometry --shape sphere --diameter 0.1 --fill 0.3 --points 1"),
        std::string("geometry --shape sphere --diameter 0.1 --fill abc")}) {
    const auto r = RunCli(args + " --json");
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(LineCount(r.err), 1) << args << "\n" << r.err;
    EXPECT_NE(r.out.find("\"exit_code\":2"), std::string::npos) << args << "\n" << r.out;  // --json: the error as JSON
  }
  const auto r =
      RunCli("geometry --shape double-cone --equator-diameter 0.1 --pole-diameter 0.12 --width 0.15 --fill 0.3");
  EXPECT_NE(r.err.find("--pole-diameter"), std::string::npos) << r.err;
  const auto f = RunCli("geometry --shape sphere --diameter 0.14 --fill 1.5");
  EXPECT_NE(f.err.find("--fill"), std::string::npos) << f.err;
}

}  // namespace
