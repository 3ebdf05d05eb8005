// Wall meshes for LIGGGHTS: closed, outward-oriented, on the wall, and enclosing the tumbler's
// volume (closed forms: 4/3 pi R^3, pi R^2 L, two frusta) within the polygon-inscription bound.
#include "tumbler/sim/stl_mesh.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <utility>

#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"

namespace tumbler::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// Every directed edge once, and its reverse once: closed 2-manifold, consistent orientation.
void ExpectClosedAndOriented(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles) {
    for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
  }
  int bad = 0;
  for (const auto& [edge, count] : directed) {
    const auto rev = directed.find({edge.second, edge.first});
    if (count != 1 || rev == directed.end() || rev->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "edges not shared by exactly two oppositely oriented triangles";
}

TEST(Icosphere, CountsRadiusVolumeAndOrientation) {
  const double R = 0.02;
  for (int level = 0; level <= 4; ++level) {
    const TriangleMesh m = Icosphere(R, level);
    EXPECT_EQ(m.triangles.size(), 20u * (1u << (2 * level)));
    EXPECT_EQ(m.vertices.size(), 10u * (1u << (2 * level)) + 2u);  // Euler: V = F/2 + 2
    for (const auto& v : m.vertices) ASSERT_NEAR(v.norm(), R, 1e-15);
    ExpectClosedAndOriented(m);
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tr = m.triangles[t];
      const Eigen::Vector3d c = (m.vertices[tr[0]] + m.vertices[tr[1]] + m.vertices[tr[2]]) / 3.0;
      ASSERT_GT(m.Normal(t).dot(c), 0.0);
    }
    // Inscribed polyhedron: volume below the sphere's by at most 3 * sagitta / R, with the
    // sagitta <= a^2 / (6 R) for facets of edge <= a (circumradius <= a / sqrt 3).
    const double vs = 4.0 / 3.0 * kPi * R * R * R;
    const double a = m.MaxEdge();
    const double deficit = 1.0 - m.EnclosedVolume() / vs;
    EXPECT_GT(deficit, 0.0);
    EXPECT_LT(deficit, a * a / (2.0 * R * R)) << "level " << level;
  }
  // Level 0 is the regular icosahedron inscribed in R: V = (5/12)(3 + sqrt5) a^3, a = R / sin(2pi/5).
  const TriangleMesh ico = Icosphere(1.0, 0);
  const double a = 1.0 / std::sin(2.0 * kPi / 5.0);
  EXPECT_NEAR(ico.EnclosedVolume(), 5.0 / 12.0 * (3.0 + std::sqrt(5.0)) * a * a * a, 1e-12);
  EXPECT_NEAR(ico.MaxEdge(), a, 1e-12);
  EXPECT_NEAR(ico.MinEdge(), a, 1e-12);
}

TEST(WallMesh, SphereFollowsThePeersLevelRule) {
  WallMeshOptions o;
  o.edge = 1.4e-3;
  EXPECT_EQ(MeshTumblerWall(Tumbler::Sphere(0.04), o).triangles.size(), 20u * 256u);   // level 4
  EXPECT_EQ(MeshTumblerWall(Tumbler::Sphere(0.08), o).triangles.size(), 20u * 1024u);  // level 5
}

void CheckRevolution(const Tumbler& tumbler, double edge, double exact_volume) {
  WallMeshOptions o;
  o.edge = edge;
  const TriangleMesh m = MeshTumblerWall(tumbler, o);
  ExpectClosedAndOriented(m);
  EXPECT_LE(m.MaxEdge(), edge * (1.0 + 1e-9));
  const double W = tumbler.half_width();
  for (const auto& v : m.vertices) {
    const double rho = std::hypot(v.x(), v.y());
    const bool on_side = std::abs(rho - tumbler.Radius(v.z())) < 1e-12;
    const bool on_end = std::abs(std::abs(v.z()) - W) < 1e-15 && rho <= tumbler.Radius(W) + 1e-12;
    ASSERT_TRUE(on_side || on_end) << v.transpose();
  }
  // Inscribed polygons: area ratio sin(2pi/n)/(2pi/n) >= 1 - (2pi/n)^2/6 with 2pi/n <~ edge/r.
  const double rmin = tumbler.Radius(W);
  const double theta = edge / rmin;
  const double ratio = m.EnclosedVolume() / exact_volume;
  EXPECT_LT(ratio, 1.0);
  EXPECT_GT(ratio, 1.0 - theta * theta / 3.0);
  EXPECT_NEAR(tumbler.Volume(), exact_volume, 1e-12 * exact_volume);
}

TEST(WallMesh, CylinderIsClosedAndEnclosesPiR2L) {
  const double R = 0.03, L = 0.05;
  CheckRevolution(Tumbler::Cylinder(2 * R, L), 2e-3, kPi * R * R * L);
}

TEST(WallMesh, DoubleConeIsClosedAndEnclosesTwoFrusta) {
  const double re = 0.05, rp = 0.0125, W = 0.075;
  const double frustum = kPi * W / 3.0 * (re * re + re * rp + rp * rp);
  CheckRevolution(Tumbler::DoubleCone(2 * re, 2 * rp, 2 * W), 2e-3, 2.0 * frustum);
}

TEST(WallMesh, RejectsBadEdge) {
  WallMeshOptions o;
  o.edge = 0.0;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THROW(MeshTumblerWall(Tumbler::Sphere(0.04), o), InputError);
  o.edge = 1e-7;
  EXPECT_THROW(MeshTumblerWall(Tumbler::Sphere(0.04), o), InputError);
}

TEST(Stl, RoundTripKeepsFacetsAndOrientation) {
  const std::filesystem::path p = std::filesystem::path(TUMBLER_TEST_TMP) / "roundtrip.stl";
  const TriangleMesh m = Icosphere(0.015, 2);
  WriteAsciiStl(m, p, "tumbler");
  const TriangleMesh back = ReadAsciiStl(p);
  ASSERT_EQ(back.triangles.size(), m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_LT((back.vertices[back.triangles[t][k]] - m.vertices[m.triangles[t][k]]).norm(), 1e-11);
    }
  }
  EXPECT_NEAR(back.EnclosedVolume(), m.EnclosedVolume(), 1e-9 * m.EnclosedVolume());
}

TEST(Stl, MalformedFileNamesTheLine) {
  const std::filesystem::path p = std::filesystem::path(TUMBLER_TEST_TMP) / "bad.stl";
  std::ofstream(p) << "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0\n";
  try {
    ReadAsciiStl(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.stl:4:"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tumbler::sim
