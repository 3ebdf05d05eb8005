// Tumbler geometry against truths computed here independently of core/src/geometry.cpp:
//  - the sphere: the closed-form spherical cap V = pi H^2 (3R - H)/3, H = R + h;
//  - double cone and cylinder: HORIZONTAL slicing (the code slices vertically, along z): the
//    cross-section at height y has area S(y) = 4 * integral_0^zmax sqrt(r(z)^2 - y^2) dz,
//    done analytically for the linear r(z) of the cone, then V(h) = integral_{-R}^{h} S(y) dy by
//    composite Simpson after y = -R cos(t) (smooth at the bottom);
//  - the paper's wall slopes; tau/T's symmetry and trend derived from the angle subtended.
#include "tumbler/core/geometry.h"

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"

namespace tumbler {
namespace {

constexpr double kPi = std::numbers::pi;

double CapVolume(double R, double h) {
  const double H = R + h;
  return kPi * H * H * (3.0 * R - H) / 3.0;
}

// Horizontal cross-section area of a double cone (R = De/2, rp = Dp/2, half width W) at
// height y, |y| < R. With k = (R - rp)/W and r = R - k z:
//   integral sqrt(r^2 - y^2) dz = (1/k) [F(R) - F(r(zmax))],
//   F(r) = r/2 sqrt(r^2 - y^2) - y^2/2 ln(r + sqrt(r^2 - y^2)).
// k = 0 is the cylinder: 4 W sqrt(R^2 - y^2).
double ConeSection(double R, double rp, double W, double y) {
  const double ay = std::abs(y);
  if (ay >= R) return 0.0;
  const double k = (R - rp) / W;
  if (k == 0.0) return 4.0 * W * std::sqrt(R * R - y * y);
  const double zmax = std::min(W, (R - ay) / k);
  const double rmin = std::max(ay, R - k * zmax);
  auto F = [y](double r) {
    const double s = std::sqrt(std::max(0.0, r * r - y * y));
    return 0.5 * r * s - 0.5 * y * y * std::log(r + s);
  };
  return 4.0 / k * (F(R) - F(rmin));
}

// V(h) = integral_{-R}^{h} S(y) dy with y = -R cos t; Simpson on pieces split at the kinks of
// S (y = +-rp, where the endwalls start/stop cutting the horizontal slice).
double HorizontalSliceVolume(double R, double rp, double W, double h) {
  if (h <= -R) return 0.0;
  h = std::min(h, R);
  auto integrand = [&](double t) { return ConeSection(R, rp, W, -R * std::cos(t)) * R * std::sin(t); };
  std::vector<double> cuts = {0.0};
  for (double yk : {-rp, rp}) {
    if (yk > -R && yk < h) cuts.push_back(std::acos(-yk / R));
  }
  cuts.push_back(std::acos(-h / R));
  double v = 0.0;
  const int n = 4000;  // even
  for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
    const double a = cuts[p], b = cuts[p + 1], dt = (b - a) / n;
    double s = integrand(a) + integrand(b);
    for (int i = 1; i < n; ++i) s += integrand(a + i * dt) * (i % 2 == 1 ? 4.0 : 2.0);
    v += s * dt / 3.0;
  }
  return v;
}

double Bisect(const std::function<double(double)>& g, double lo, double hi) {
  for (int i = 0; i < 200 && hi - lo > 1e-15 * (std::abs(lo) + std::abs(hi)); ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(Geometry, SegmentAreaLimits) {
  EXPECT_DOUBLE_EQ(SegmentArea(2.0, -2.0), 0.0);
  EXPECT_DOUBLE_EQ(SegmentArea(2.0, 2.0), kPi * 4.0);
  EXPECT_NEAR(SegmentArea(2.0, 0.0), kPi * 2.0, 1e-14);
  // Complement symmetry: A(h) + A(-h) = pi r^2.
  for (double h : {-1.7, -0.3, 0.9}) EXPECT_NEAR(SegmentArea(2.0, h) + SegmentArea(2.0, -h), 4.0 * kPi, 1e-13);
}

TEST(Geometry, SphereFilledVolumeMatchesSphericalCap) {
  const double R = 0.07;
  const Tumbler t = Tumbler::Sphere(2 * R);
  EXPECT_NEAR(t.Volume(), 4.0 / 3.0 * kPi * R * R * R, 1e-18);
  for (double u = -0.999; u < 1.0; u += 0.037) {
    const double h = u * R;
    EXPECT_NEAR(t.FilledVolume(h), CapVolume(R, h), 1e-10 * t.Volume()) << "h/R = " << u;
  }
}

TEST(Geometry, SphereLevelMatchesCapRoot) {
  const double R = 0.07;
  const Tumbler t = Tumbler::Sphere(2 * R);
  for (double f : {1e-6, 0.01, 0.05, 0.2, 0.3, 0.5, 0.7, 0.97, 1 - 1e-6}) {
    FreeSurfaceOptions o;
    o.fill = f;
    const FreeSurface s = SolveFreeSurface(t, o);
    const double truth = Bisect([&](double h) { return CapVolume(R, h) / t.Volume() - f; }, -R, R);
    EXPECT_NEAR(s.level, truth, 1e-9 * R) << "f = " << f;
    EXPECT_NEAR(FreeSurfaceLevel(t, f), truth, 1e-9 * R) << "f = " << f;
    EXPECT_NEAR(s.half_width, std::sqrt(R * R - truth * truth), 1e-6 * R) << "f = " << f;
    EXPECT_LT(s.volume_error, 1e-9);
  }
  FreeSurfaceOptions half;
  half.fill = 0.5;
  EXPECT_NEAR(SolveFreeSurface(t, half).level, 0.0, 1e-12);
}

TEST(Geometry, DoubleConeAndCylinderMatchHorizontalSlicing) {
  struct Case {
    double De, Dp, width;
  };
  // The paper's cones (Sec. V) and a cylinder-like cone, in m.
  const std::vector<Case> cones = {
      {0.08, 0.025, 0.15}, {0.10, 0.025, 0.15}, {0.12, 0.025, 0.15}, {0.14, 0.025, 0.15}, {0.14, 0.065, 0.15}};
  for (const Case& c : cones) {
    const Tumbler t = Tumbler::DoubleCone(c.De, c.Dp, c.width);
    const double R = c.De / 2, rp = c.Dp / 2, W = c.width / 2;
    EXPECT_NEAR(t.Volume(), HorizontalSliceVolume(R, rp, W, R), 1e-9 * t.Volume());
    for (double u : {-0.95, -0.6, -rp / R, -0.1, 0.0, 0.25, rp / R, 0.8}) {
      EXPECT_NEAR(t.FilledVolume(u * R), HorizontalSliceVolume(R, rp, W, u * R), 1e-9 * t.Volume())
          << "De " << c.De << " h/R " << u;
    }
    for (double f : {1e-6, 0.05, 0.3, 0.5, 0.8, 0.97, 1 - 1e-6}) {
      FreeSurfaceOptions o;
      o.fill = f;
      const FreeSurface s = SolveFreeSurface(t, o);
      const double vt = HorizontalSliceVolume(R, rp, W, R);
      const double truth = Bisect([&](double h) { return HorizontalSliceVolume(R, rp, W, h) / vt - f; }, -R, R);
      EXPECT_NEAR(s.level, truth, 1e-7 * R) << "De " << c.De << " f " << f;
      // Independent half width: the surface spans r(z) >= |h|, r linear.
      const double w = std::abs(truth) <= rp ? W : W * (R - std::abs(truth)) / (R - rp);
      EXPECT_NEAR(s.half_width, w, 1e-6 * R) << "De " << c.De << " f " << f;
      EXPECT_TRUE(std::isfinite(s.level));
    }
  }
  const Tumbler cyl = Tumbler::Cylinder(0.05, 0.2);
  const double R = 0.025, W = 0.1;
  EXPECT_NEAR(cyl.Volume(), kPi * R * R * 0.2, 1e-15);
  for (double f : {0.02, 0.3, 0.5, 0.9}) {
    FreeSurfaceOptions o;
    o.fill = f;
    const FreeSurface s = SolveFreeSurface(cyl, o);
    const double vt = HorizontalSliceVolume(R, R, W, R);
    const double truth = Bisect([&](double h) { return HorizontalSliceVolume(R, R, W, h) / vt - f; }, -R, R);
    EXPECT_NEAR(s.level, truth, 1e-7 * R) << "cylinder f " << f;
    EXPECT_DOUBLE_EQ(s.half_width, W);
    EXPECT_TRUE(s.reaches_endwalls);
    // The flowing layer has the same length everywhere in a cylinder.
    EXPECT_NEAR(s.profile.front().flowing_length, s.profile[s.profile.size() / 2].flowing_length, 1e-15);
  }
}

TEST(Geometry, PaperWallSlopes) {
  // Sec. V: Dp = 2.5 cm, 2W = 15 cm, De = 8, 10, 12, 14 cm -> 20.1, 26.6, 32.3, 37.5 degrees.
  const double expected[] = {20.1, 26.6, 32.3, 37.5};
  const double de[] = {0.08, 0.10, 0.12, 0.14};
  for (int i = 0; i < 4; ++i) {
    const Tumbler t = Tumbler::DoubleCone(de[i], 0.025, 0.15);
    for (double z : {0.0, 0.03, -0.07}) EXPECT_NEAR(t.WallSlope(z) * 180 / kPi, expected[i], 0.05) << de[i];
  }
  // De = 14 cm, Dp = 6.5 cm has the slope of De = 10 cm: 26.6 degrees.
  EXPECT_NEAR(Tumbler::DoubleCone(0.14, 0.065, 0.15).WallSlope(0.01) * 180 / kPi, 26.6, 0.05);
  // Sphere: asin(|z|/R); the cylinder is flat.
  EXPECT_NEAR(Tumbler::Sphere(0.14).WallSlope(0.035), kPi / 6, 1e-12);
  EXPECT_EQ(Tumbler::Cylinder(0.1, 0.2).WallSlope(0.05), 0.0);
}

TEST(Geometry, TauOverTIsOneHalfEverywhereAtHalfFill) {
  for (const Tumbler& t :
       {Tumbler::Sphere(0.14), Tumbler::DoubleCone(0.12, 0.025, 0.15), Tumbler::Cylinder(0.1, 0.3)}) {
    FreeSurfaceOptions o;
    o.fill = 0.5;
    o.points = 41;
    const FreeSurface s = SolveFreeSurface(t, o);
    EXPECT_EQ(s.level, 0.0);
    for (const FreeSurfacePoint& p : s.profile) {
      EXPECT_NEAR(p.tau_over_T, 0.5, 1e-9) << ToString(t.shape()) << " z " << p.z;
    }
  }
}

TEST(Geometry, TauOverTTrendFollowsTheGeometryNotThePaperSentence) {
  // Derived: tau/T = acos(-h/r)/pi. f < 50 %: h < 0, tau/T falls from the equator toward 0
  // at the surface edge; f > 50 %: rises toward 1. (The paper's Sec. II sentence swaps them.)
  const Tumbler t = Tumbler::Sphere(0.14);
  FreeSurfaceOptions o;
  o.points = 201;
  o.fill = 0.3;
  const FreeSurface low = SolveFreeSurface(t, o);
  o.fill = 0.7;
  const FreeSurface high = SolveFreeSurface(t, o);
  EXPECT_LT(low.level, 0.0);
  EXPECT_GT(high.level, 0.0);
  // Equator to edge (z from 0 to w: second half of the profile).
  for (std::size_t i = 101; i < 201; ++i) {
    EXPECT_LT(low.profile[i].tau_over_T, low.profile[i - 1].tau_over_T + 1e-15);
    EXPECT_GT(high.profile[i].tau_over_T, high.profile[i - 1].tau_over_T - 1e-15);
  }
  EXPECT_LT(low.profile[100].tau_over_T, 0.5);
  EXPECT_NEAR(low.profile.back().tau_over_T, 0.0, 1e-3);
  EXPECT_NEAR(high.profile.back().tau_over_T, 1.0, 1e-3);
  // Independent check at one point: the angle subtended below the chord at the equator.
  const double h = low.level, R = 0.07;
  // The arc above the chord y = h spans 2 acos(h/R) about the upward vertical; the bed the rest.
  const double phi = 2 * kPi - 2 * std::acos(h / R);
  EXPECT_NEAR(low.profile[100].tau_over_T, phi / (2 * kPi), 1e-12);
  // For fixed z, tau/T increases with f (the paper's first statement, which holds).
  EXPECT_LT(low.profile[100].tau_over_T, high.profile[100].tau_over_T);
  // Symmetric about the equator.
  EXPECT_NEAR(low.profile[20].tau_over_T, low.profile[180].tau_over_T, 1e-12);
}

TEST(Geometry, ExtremeFillsAreFinite) {
  for (const Tumbler& t :
       {Tumbler::Sphere(0.14), Tumbler::DoubleCone(0.14, 0.025, 0.15), Tumbler::Cylinder(0.1, 0.3)}) {
    for (double f : {1e-6, 1 - 1e-6}) {
      FreeSurfaceOptions o;
      o.fill = f;
      const FreeSurface s = SolveFreeSurface(t, o);
      EXPECT_TRUE(std::isfinite(s.level));
      EXPECT_TRUE(std::isfinite(s.half_width));
      EXPECT_LT(std::abs(s.level), t.max_radius());
      EXPECT_LT(s.volume_error, 1e-3 * std::min(f, 1 - f)) << ToString(t.shape()) << " f " << f;
      for (const FreeSurfacePoint& p : s.profile) {
        EXPECT_TRUE(std::isfinite(p.tau_over_T) && std::isfinite(p.flowing_length));
        EXPECT_GE(p.tau_over_T, 0.0);
        EXPECT_LE(p.tau_over_T, 1.0);
      }
      EXPECT_EQ(s.level < 0, f < 0.5);
    }
  }
}

TEST(Geometry, FlowingLengthIsTheChord) {
  const Tumbler t = Tumbler::DoubleCone(0.12, 0.025, 0.15);
  FreeSurfaceOptions o;
  o.fill = 0.3;
  o.points = 11;
  const FreeSurface s = SolveFreeSurface(t, o);
  for (const FreeSurfacePoint& p : s.profile) {
    const double r = 0.06 - (0.06 - 0.0125) * std::abs(p.z) / 0.075;
    EXPECT_NEAR(p.radius, r, 1e-15);
    const double L = r > std::abs(s.level) ? 2 * std::sqrt(r * r - s.level * s.level) : 0.0;
    EXPECT_NEAR(p.flowing_length, L, 1e-12);
  }
  EXPECT_DOUBLE_EQ(s.profile.front().z, -s.half_width);
  EXPECT_DOUBLE_EQ(s.profile.back().z, s.half_width);
}

TEST(Geometry, BadOptionsThrowInputError) {
  EXPECT_THROW(Tumbler::Sphere(0.0), InputError);
  EXPECT_THROW(Tumbler::Sphere(-0.1), InputError);
  EXPECT_THROW(Tumbler::Sphere(std::nan("")), InputError);
  EXPECT_THROW(Tumbler::DoubleCone(0.1, 0.12, 0.15), InputError);  // Dp > De
  EXPECT_THROW(Tumbler::DoubleCone(0.1, 0.0, 0.15), InputError);
  EXPECT_THROW(Tumbler::DoubleCone(0.1, 0.02, -1), InputError);
  EXPECT_THROW(Tumbler::Cylinder(0.1, 0.0), InputError);
  const Tumbler t = Tumbler::Sphere(0.1);
  for (double f : {0.0, 1.0, -0.1, 1.5, std::nan("")}) {
    FreeSurfaceOptions o;
    o.fill = f;
    EXPECT_THROW(SolveFreeSurface(t, o), InputError) << f;
  }
  FreeSurfaceOptions o;
  o.points = 1;
  EXPECT_THROW(SolveFreeSurface(t, o), InputError);
  try {
    Tumbler::DoubleCone(0.1, 0.12, 0.15);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pole_diameter"), std::string::npos);
  }
  TumblerShape shape;
  EXPECT_TRUE(ParseTumblerShape("double-cone", &shape));
  EXPECT_EQ(shape, TumblerShape::kDoubleCone);
  EXPECT_FALSE(ParseTumblerShape("cube", &shape));
}

}  // namespace
}  // namespace tumbler
