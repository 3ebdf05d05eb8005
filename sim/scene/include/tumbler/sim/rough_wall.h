#pragma once
// Rough walls (the paper's double cones): a monolayer of fixed particles on a wall shape,
// turning rigidly with the tumbler. The loader calls RoughWallPositions when the scene says
// wall = "rough", adds each position with AddFixedSphere (model.h) and, instead of the smooth
// wall itself, adds BackstopWall(...) as the container: a smooth wall pushed outward so a bead
// that finds a gap between wall particles is still held (it touches the backstop only there).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/sim/model.h"

namespace tumbler::sim {

struct RoughWallOptions {
  double diameter = 0.0;  // wall-particle diameter, m (the paper: the beads' diameter)
  double spacing = 1.0;   // centre-to-centre spacing in wall-particle diameters (>= 1: no overlap)
  bool IsValid(std::string* why) const;
};

// Centres (m, at wall_angle = 0) of a monolayer of spheres ON the surface of `wall` (sphere,
// cylinder or double cone, endwalls included): rings around z along the meridian, ring
// spacing and in-ring spacing = spacing * diameter, alternate rings offset by half a step.
// Each centre lies on the wall surface, so half of each wall particle protrudes inward.
// Throws InputError for a plane or invalid options.
std::vector<Eigen::Vector3d> RoughWallPositions(const Wall& wall, const RoughWallOptions& options);

// The smooth wall to keep behind a rough wall: the same shape grown by `offset` (m; sensible:
// the wall-particle radius), so it touches beads only where they sink into a gap.
Wall BackstopWall(const Wall& wall, double offset);

}  // namespace tumbler::sim
