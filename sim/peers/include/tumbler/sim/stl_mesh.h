#pragma once
// Triangle meshes of the tumbler wall, for engines that model walls as meshes (LIGGGHTS
// `fix mesh/surface`). Tumbler coordinates: rotation axis z, centre at the origin.
//
//  - sphere: a geodesic icosphere (the icosahedron subdivided 4:1 `level` times), every vertex
//    on the sphere of radius R, so the facets lie inside it by at most the sagitta
//    (~ edge^2 / (6 R), 1.4e-5 m for a 1.3 mm edge at R = 2 cm);
//  - cylinder and double cone: a surface of revolution of r(z) (rings of vertices on the wall,
//    alternate rings turned by half a segment, so the facets are near equilateral with edges
//    <= `edge`), closed by two flat endwall discs at z = +-W (concentric rings down to a
//    centre vertex on the axis).
// Every mesh is closed and oriented: facet normals (right-hand rule on the vertex order) point
// out of the tumbler, so the enclosed (signed) volume is positive.
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "tumbler/core/geometry.h"

namespace tumbler::sim {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;      // (n_vertices), m
  std::vector<std::array<int, 3>> triangles;  // (n_triangles) vertex indices, outward normal

  Eigen::Vector3d Normal(std::size_t t) const;  // unit normal of triangle t
  double Area(std::size_t t) const;             // m^2
  double EnclosedVolume() const;                // signed volume (divergence theorem), m^3
  double MaxEdge() const;                       // longest edge, m
  double MinEdge() const;                       // shortest edge, m
};

struct WallMeshOptions {
  // Target facet edge, m. Sphere: the smallest icosphere level whose typical edge
  // 1.05 R / 2^level is <= edge (the peers' rule with 1.4 mm = 0.7 d for d = 2 mm: level 4 at
  // D = 4 cm, 5 at D = 8 cm); surfaces of revolution: every edge <= edge.
  double edge = 1.4e-3;
  bool IsValid(std::string* why) const;  // 0 < edge, finite
};

// Icosphere of radius R (m) with 20 * 4^level triangles, edge ~ 1.05 R / 2^level.
TriangleMesh Icosphere(double radius, int level);

// The wall of `tumbler` (closed, outward normals) with facet edges ~ options.edge (see there).
// At most ~2e6 triangles (else InputError: edge too small for the tumbler).
// Throws InputError if !options.IsValid.
TriangleMesh MeshTumblerWall(const Tumbler& tumbler, const WallMeshOptions& options);

// ASCII STL ("solid <name>" ... "endsolid <name>"), coordinates in m with 9 significant
// digits, written through AtomicFile. Throws InputError if the file cannot be written.
void WriteAsciiStl(const TriangleMesh& mesh, const std::filesystem::path& path,
                   std::string_view solid_name = "tumbler");
// The text WriteAsciiStl writes.
std::string AsciiStlText(const TriangleMesh& mesh, std::string_view solid_name = "tumbler");

// Reads an ASCII STL back (vertices are not merged: 3 per facet). InputError "file:line: ..."
// on malformed input.
TriangleMesh ReadAsciiStl(const std::filesystem::path& path);

}  // namespace tumbler::sim
