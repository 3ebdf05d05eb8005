#pragma once
// The free surface of a tumbling bed from one frame: the dynamic angle of repose beta (paper
// Sec. IV A: "the 23 deg repose angle of the tumbling particles"). THE one measurement of it in
// the project (the free-surface observer, tests/slow/repose_test.cpp and bench/dem_timestep.cpp
// all call FitFreeSurface).
//
// Method: the beads (species >= 0, or all when the frame has no species) in the central region
// |z| < axial_fraction * W and |x| < chord_fraction * (local half chord of the surface at the
// expected level h) are binned in square columns of `cell` d x `cell` d in (x, z); the highest
// bead centre of each column is a surface bead; a least-squares plane y = a + b x + c z through
// the surface beads' centres gives the angle beta = atan(b), the slope in the xy projection
// (flow along x). Rotation about +z (omega > 0) raises the bed at +x, so beta > 0 there.
#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"

namespace tumbler::sim {

struct FreeSurfaceFitOptions {
  TumblerGeometry tumbler;         // shape (for the half chord r(z)^2 - h^2), centred at the origin
  double particle_diameter = 0.0;  // d, m (> 0)
  double level = 0.0;              // expected free-surface level h above the axis, m
  double cell = 2.0;               // column width, in d
  double axial_fraction = 0.5;     // |z| < axial_fraction * W (W: half width of the tumbler)
  double chord_fraction = 0.6;     // |x| < chord_fraction * sqrt(r(z)^2 - h^2)
  bool IsValid(std::string* why) const;
};

struct FreeSurfaceFit {
  bool ok = false;       // at least 3 columns and a non-singular fit
  double angle = 0.0;    // beta = atan(b), rad (signed; > 0 when the bed rises toward +x)
  double slope_x = 0.0;  // b
  double slope_z = 0.0;  // c (0 for a surface level along the axis)
  double height = 0.0;   // a: the plane of the surface beads' centres at x = z = 0, m
  double rms = 0.0;      // rms residual of the centres about the plane, m
  int columns = 0;       // surface beads used
  double mean_vx = 0.0;  // mean x velocity of the surface beads, m/s (NaN without velocities)
};

// Throws InputError if !options.IsValid.
FreeSurfaceFit FitFreeSurface(const FrameView& frame, const FreeSurfaceFitOptions& options);

}  // namespace tumbler::sim
