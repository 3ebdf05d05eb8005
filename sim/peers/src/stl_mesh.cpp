#include "tumbler/sim/stl_mesh.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <utility>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"

namespace tumbler::sim {
namespace {

constexpr std::size_t kMaxTriangles = 2'000'000;
const double kArc = std::sqrt(3.0) / 2.0;  // arc and meridian steps, in units of the edge

// Index of a ring vertex and its angle about z.
struct RingVertex {
  int index;
  double angle;  // rad, in [0, 2 pi) after the ring's offset
};
using Ring = std::vector<RingVertex>;

Ring MakeRing(TriangleMesh& mesh, double radius, double z, int segments, double offset) {
  Ring ring;
  ring.reserve(segments);
  for (int k = 0; k < segments; ++k) {
    const double a = offset + 2.0 * std::numbers::pi * k / segments;
    ring.push_back({static_cast<int>(mesh.vertices.size()), a});
    mesh.vertices.emplace_back(radius * std::cos(a), radius * std::sin(a), z);
  }
  return ring;
}

// Adds triangle (a, b, c), flipped if its normal does not point along `outward`.
void AddOriented(TriangleMesh& mesh, int a, int b, int c, const Eigen::Vector3d& outward) {
  const Eigen::Vector3d& pa = mesh.vertices[a];
  const Eigen::Vector3d n = (mesh.vertices[b] - pa).cross(mesh.vertices[c] - pa);
  if (n.dot(outward) >= 0.0) {
    mesh.triangles.push_back({a, b, c});
  } else {
    mesh.triangles.push_back({a, c, b});
  }
}

// Outward direction of a facet with centroid c on a side wall (radial) or endwall (axial).
enum class Facing { kRadial, kAxial };
Eigen::Vector3d Outward(const TriangleMesh& mesh, int a, int b, int c, Facing facing) {
  const Eigen::Vector3d centroid = (mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) / 3.0;
  if (facing == Facing::kRadial) return {centroid.x(), centroid.y(), 0.0};
  return {0.0, 0.0, centroid.z() > 0.0 ? 1.0 : -1.0};
}

// Triangulates the band between two closed rings (any vertex counts; each ring's angles
// increase from its first vertex, both first vertices within one segment of angle 0), walking
// both by angle and always advancing the ring whose next vertex comes first.
void Zip(TriangleMesh& mesh, const Ring& a, const Ring& b, Facing facing) {
  const double two_pi = 2.0 * std::numbers::pi;
  const std::size_t na = a.size(), nb = b.size();
  auto angle = [two_pi](const Ring& r, std::size_t i) {  // i in [0, n]; r[n] = r[0] + 2 pi
    return i < r.size() ? r[i].angle : r[0].angle + two_pi;
  };
  std::size_t i = 0, j = 0;
  while (i < na || j < nb) {
    const int ai = a[i % na].index, bj = b[j % nb].index;
    const bool advance_a = j == nb || (i < na && angle(a, i + 1) <= angle(b, j + 1));
    if (advance_a) {
      const int an = a[(i + 1) % na].index;
      AddOriented(mesh, ai, an, bj, Outward(mesh, ai, an, bj, facing));
      ++i;
    } else {
      const int bn = b[(j + 1) % nb].index;
      AddOriented(mesh, ai, bn, bj, Outward(mesh, ai, bn, bj, facing));
      ++j;
    }
  }
}

// A flat endwall disc at z = z_end bounded by `rim` (radius r_end): concentric rings inward
// to a centre vertex.
void Endwall(TriangleMesh& mesh, const Ring& rim, double r_end, double z_end, double edge) {
  // Radial steps <= edge/2 and arcs <= edge sqrt(3)/2: every edge between two rings spans at
  // most one segment angle of either ring (the zip walks both by angle), so it is <= edge.
  const int rings = std::max(1, static_cast<int>(std::ceil(r_end / (0.5 * edge))));
  Ring outer = rim;
  for (int j = rings - 1; j >= 1; --j) {
    const double rho = r_end * j / rings;
    // |p - q|^2 <= (r1 - r2)^2 + r1 r2 dtheta^2: bound the arc at the geometric mean radius of
    // this ring and the next one out.
    const double rho_out = r_end * (j + 1) / rings;
    const int segments =
        std::max(6, static_cast<int>(std::ceil(2.0 * std::numbers::pi * std::sqrt(rho * rho_out) / (kArc * edge))));
    const double offset = (j % 2) * std::numbers::pi / segments;
    Ring inner = MakeRing(mesh, rho, z_end, segments, offset);
    Zip(mesh, outer, inner, Facing::kAxial);
    outer = std::move(inner);
  }
  const int centre = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(0.0, 0.0, z_end);
  for (std::size_t k = 0; k < outer.size(); ++k) {
    const int a = outer[k].index, b = outer[(k + 1) % outer.size()].index;
    AddOriented(mesh, a, b, centre, Outward(mesh, a, b, centre, Facing::kAxial));
  }
}

TriangleMesh Revolution(const Tumbler& tumbler, double edge) {
  const double W = tumbler.half_width();
  const double r_max = tumbler.max_radius();
  // Arcs <= edge sqrt(3)/2 at r_max, meridian steps <= edge sqrt(3)/2, alternate rings turned by
  // half a segment: the diagonals are <= sqrt(3/4 + 3/16) edge < edge.
  const int segments = std::max(6, static_cast<int>(std::ceil(2.0 * std::numbers::pi * r_max / (kArc * edge))));
  // Ring positions: z = 0 (the double cone's kink) and both halves sampled by meridian length.
  const double step = kArc * edge;
  const double r_end = tumbler.Radius(W);
  const double meridian = std::hypot(W, r_max - r_end);  // per half (straight generator)
  const int half_rings = std::max(1, static_cast<int>(std::ceil(meridian / step)));
  const double est = 2.0 * half_rings * segments;
  if (est > kMaxTriangles) {
    throw InputError(
        fmt::format("wall mesh: edge {:g} m is too small for a tumbler of half width "
                    "{:g} m (> {} triangles)",
                    edge, W, kMaxTriangles));
  }
  TriangleMesh mesh;
  std::vector<Ring> rings;
  for (int k = -half_rings; k <= half_rings; ++k) {
    double z = W * k / half_rings;
    if (k == -half_rings) z = -W;
    if (k == half_rings) z = W;
    const double offset = ((k + half_rings) % 2) * std::numbers::pi / segments;
    rings.push_back(MakeRing(mesh, tumbler.Radius(z), z, segments, offset));
  }
  for (std::size_t k = 0; k + 1 < rings.size(); ++k) Zip(mesh, rings[k], rings[k + 1], Facing::kRadial);
  Endwall(mesh, rings.front(), r_end, -W, edge);
  Endwall(mesh, rings.back(), r_end, W, edge);
  return mesh;
}

double Edge(const TriangleMesh& m, std::size_t t, int e) {
  const auto& tr = m.triangles[t];
  return (m.vertices[tr[e]] - m.vertices[tr[(e + 1) % 3]]).norm();
}

}  // namespace

Eigen::Vector3d TriangleMesh::Normal(std::size_t t) const {
  const auto& tr = triangles[t];
  return (vertices[tr[1]] - vertices[tr[0]]).cross(vertices[tr[2]] - vertices[tr[0]]).normalized();
}

double TriangleMesh::Area(std::size_t t) const {
  const auto& tr = triangles[t];
  return 0.5 * (vertices[tr[1]] - vertices[tr[0]]).cross(vertices[tr[2]] - vertices[tr[0]]).norm();
}

double TriangleMesh::EnclosedVolume() const {
  double v = 0.0;
  for (const auto& tr : triangles) {
    v += vertices[tr[0]].dot(vertices[tr[1]].cross(vertices[tr[2]]));
  }
  return v / 6.0;
}

double TriangleMesh::MaxEdge() const {
  double m = 0.0;
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int e = 0; e < 3; ++e) m = std::max(m, Edge(*this, t, e));
  return m;
}

double TriangleMesh::MinEdge() const {
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int e = 0; e < 3; ++e) m = std::min(m, Edge(*this, t, e));
  return m;
}

bool WallMeshOptions::IsValid(std::string* why) const {
  if (!(edge > 0.0) || !std::isfinite(edge)) {
    if (why) *why = fmt::format("edge: expected a length > 0 m, got {:g}", edge);
    return false;
  }
  return true;
}

TriangleMesh Icosphere(double radius, int level) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> cache;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = cache.find(key);
      if (it != cache.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      cache.emplace(key, id);
      return id;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(4 * f.size());
    for (const auto& [a, b, c] : f) {
      const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.push_back({a, ab, ca});
      next.push_back({b, bc, ab});
      next.push_back({c, ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  TriangleMesh mesh;
  mesh.vertices.reserve(v.size());
  for (const auto& p : v) mesh.vertices.push_back(radius * p);
  mesh.triangles.reserve(f.size());
  for (const auto& [a, b, c] : f) {
    const Eigen::Vector3d centroid = mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c];
    AddOriented(mesh, a, b, c, centroid);
  }
  return mesh;
}

TriangleMesh MeshTumblerWall(const Tumbler& tumbler, const WallMeshOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("wall mesh: " + why);
  if (tumbler.shape() == TumblerShape::kSphere) {
    const double R = tumbler.max_radius();
    int level = 0;
    while (1.05 * R / std::ldexp(1.0, level) > options.edge) ++level;
    if (20.0 * std::pow(4.0, level) > kMaxTriangles) {
      throw InputError(
          fmt::format("wall mesh: edge {:g} m is too small for a sphere of radius "
                      "{:g} m (> {} triangles)",
                      options.edge, R, kMaxTriangles));
    }
    return Icosphere(R, level);
  }
  return Revolution(tumbler, options.edge);
}

std::string AsciiStlText(const TriangleMesh& mesh, std::string_view solid_name) {
  std::string out = fmt::format("solid {}\n", solid_name);
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3d n = mesh.Normal(t);
    out += fmt::format(" facet normal {:.6e} {:.6e} {:.6e}\n  outer loop\n", n.x(), n.y(), n.z());
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = mesh.vertices[mesh.triangles[t][k]];
      out += fmt::format("   vertex {:.9e} {:.9e} {:.9e}\n", p.x(), p.y(), p.z());
    }
    out += "  endloop\n endfacet\n";
  }
  out += fmt::format("endsolid {}\n", solid_name);
  return out;
}

void WriteAsciiStl(const TriangleMesh& mesh, const std::filesystem::path& path, std::string_view solid_name) {
  WriteFileAtomically(path, AsciiStlText(mesh, solid_name));
}

TriangleMesh ReadAsciiStl(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open", path.string()));
  TriangleMesh mesh;
  std::string line;
  int lineno = 0;
  int in_facet = 0;
  bool solid = false;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ss(line);
    std::string word;
    if (!(ss >> word)) continue;
    auto fail = [&](const std::string& what) {
      return InputError(fmt::format("{}:{}: {}", path.string(), lineno, what));
    };
    if (word == "solid") {
      solid = true;
    } else if (!solid) {
      throw fail("expected 'solid <name>' (ASCII STL), got '" + word + "'");
    } else if (word == "facet") {
      in_facet = 0;
    } else if (word == "vertex") {
      Eigen::Vector3d p;
      if (!(ss >> p.x() >> p.y() >> p.z())) throw fail("expected 'vertex x y z'");
      mesh.vertices.push_back(p);
      if (++in_facet == 3) {
        const int n = static_cast<int>(mesh.vertices.size());
        mesh.triangles.push_back({n - 3, n - 2, n - 1});
      } else if (in_facet > 3) {
        throw fail("more than 3 vertices in a facet");
      }
    } else if (word == "endfacet") {
      if (in_facet != 3) throw fail("facet with fewer than 3 vertices");
    }
  }
  if (!solid) throw InputError(fmt::format("{}: empty file, expected an ASCII STL", path.string()));
  return mesh;
}

}  // namespace tumbler::sim
