#pragma once
// The DEM engine's mutable STATE (MuJoCo habit): everything Step changes. Structure of arrays;
// every per-particle array is in SLOT order (the engine re-sorts particles by grid cell for
// cache locality): slot s holds particle id[s] (the Model's index). Use GatherById (step.h) or
// slot_of[id] to report in particle-id order. Moving particles occupy slots [0, n_moving),
// fixed (rough-wall) particles [n_moving, n).
//
// A checkpoint that must resume BITWISE has to keep every array listed by
// ForEachCheckpointArray below (neighbour lists and the slot order included: the order of
// force summation depends on them) plus the scalars step, time, wall_angle, rebuilds.
#include <cstdint>
#include <string>
#include <vector>

#include "tumbler/sim/neighbor.h"

namespace tumbler::sim {

// Numerical trouble, counted (never thrown). A test fixture fails on any nonzero counter.
struct Warnings {
  std::int64_t nonfinite = 0;         // particles found with a NaN/inf position or velocity (checked
                                      // at every neighbour rebuild; such a particle is left out of
                                      // the grid, so it meets no contacts, and is never fixed up)
  std::int64_t overlap = 0;           // contact evaluations with overlap > overlap_warn_fraction * d
  std::int64_t outside = 0;           // particles found outside the container wall at a rebuild
                                      // (centre beyond the wall by more than its radius)
  double max_overlap_fraction = 0.0;  // largest overlap / smaller diameter seen
  std::int64_t total() const { return nonfinite + overlap + outside; }
  std::string Describe() const;  // "nonfinite 0, overlap 3 (max 0.12 d), outside 0"
};

// Wall-clock seconds spent, accumulated over Steps (the `timing` JSON of `tumbler sim`).
struct Timing {
  double pair = 0.0;       // particle-particle forces
  double wall = 0.0;       // particle-wall forces
  double integrate = 0.0;  // velocity Verlet, fixed-particle motion, force reduction
  double neighbor = 0.0;   // grid, lists, re-sort, history transfer, warning checks
};

struct State {
  int n = 0;         // particles (= model.n)
  int n_moving = 0;  // moving particles: slots [0, n_moving)

  // ---- kinematics, slot order --------------------------------------------------------
  std::vector<double> x;       // (n x 3), m, position
  std::vector<double> v;       // (n x 3), m/s, velocity
  std::vector<double> omega;   // (n x 3), rad/s, angular velocity
  std::vector<double> force;   // (n x 3), N, total force of the last evaluation (incl. gravity);
                               // fixed particles: the contact forces the beads exert on them
  std::vector<double> torque;  // (n x 3), N m, total torque of the last evaluation (about the
                               // particle centre)

  // ---- slot order --------------------------------------------------------------------
  std::vector<std::int32_t> id;       // (n) particle id of each slot
  std::vector<std::int32_t> slot_of;  // (n) slot of each particle id

  // ---- per-slot copies of the Model's particle properties (derived, rebuilt on re-sort) -----
  std::vector<double> radius;       // (n), m
  std::vector<double> inv_mass;     // (n), 1/kg (0: fixed)
  std::vector<double> inv_inertia;  // (n), 1/(kg m^2) (0: fixed)
  std::vector<double> x_ref;        // (n x 3), m, fixed particles' reference positions

  // ---- neighbours and contact history ---------------------------------------------------
  PairList pairs;
  WallList wall_contacts;
  std::vector<double> x_at_build;  // (n x 3), m, positions at the last rebuild
  CellGrid grid;                   // scratch
  ForceBlocks blocks;              // scratch: the work units of a force evaluation

  // ---- clocks and counters ------------------------------------------------------------
  std::int64_t step = 0;      // steps taken
  double time = 0.0;          // s, simulated time (step * dt when dt never changed)
  double wall_angle = 0.0;    // rad, rotation of the walls about +z so far (sum of omega dt)
  std::int64_t rebuilds = 0;  // neighbour-list rebuilds so far
  bool forces_valid = false;  // force/torque hold the forces of the current x, v (set by
                              // the first Step or by MakeState)
  Warnings warnings;
  Timing timing;
};

// Calls f(name, vector&) for every array a bitwise checkpoint must hold (vectors of double or
// std::int32_t). Scalars to keep as well: n, n_moving, step, time, wall_angle, rebuilds,
// forces_valid, warnings. After restoring the arrays call RestoreDerived(model, state) (step.h).
template <class F>
void ForEachCheckpointArray(State& s, F&& f) {
  f("x", s.x);
  f("v", s.v);
  f("omega", s.omega);
  f("force", s.force);
  f("torque", s.torque);
  f("id", s.id);
  f("pairs_start", s.pairs.start);
  f("pairs_partner", s.pairs.partner);
  f("pairs_zeta", s.pairs.zeta);
  f("wall_slot", s.wall_contacts.slot);
  f("wall_primitive", s.wall_contacts.primitive);
  f("wall_zeta", s.wall_contacts.zeta);
  f("x_at_build", s.x_at_build);
}

}  // namespace tumbler::sim
