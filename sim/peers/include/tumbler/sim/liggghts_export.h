#pragma once
// A tumbler scene as a LIGGGHTS 3.8 run (MPI, clusters): `tumbler export liggghts`.
//
// DIR/ after ExportLiggghts:
//   in.tumbler           the deck (atom_style granular, units si)
//   particles.data       the initial beads: the SAME lattice positions, diameters and seed as
//                        `tumbler sim` (fill.h BuildScene), so both engines start alike
//   tumbler_wall.stl     the wall mesh (stl_mesh.h), tumbler coordinates
//   run.sh               mpirun --allow-run-as-root -np N liggghts -in in.tumbler
//   scene.toml           the scene text, verbatim (import puts it into /meta)
//   tumbler_export.json  dt, step counts, effects, contact: what `tumbler import liggghts` reads
// LIGGGHTS writes beside them: dump.<step>.liggghts (one file per snapshot), rotation_start.txt
// (the settling steps), log.liggghts.
//
// Physics, the same numbers as the tumbler run (scene.contact, paper appendix B):
//   pair_style gran model hooke/stiffness tangential history tangential_damping off, with
//   fix property/global kn / kt / gamman / gammat / coefficientFriction peratomtypepair 4:
//   LIGGGHTS's F_n = kn delta - m_eff gamman v_n, so gamman = 2 gamma_n (1/s) reproduces
//   tumbler's F_n = k_n delta - 2 gamma_n m_eff v_n; kt = k_s; no tangential dashpot; the
//   Coulomb cap mu |F_n|. Pairs with the wall (type 2) use the wall law (k_n,pw = 2 k_n,pp for
//   t_c, e from appendix B). The tracer uses the bead-bead law with its own mass in m_eff, as
//   in tumbler (constant k_n, damping with the pair's m_eff).
// Axes: tumbler's (rotation axis z through the origin, gravity -y), so the dumps come back in
// tumbler coordinates. The wall is a static mesh with surface velocity omega z^ x r
// (`surface_ang_vel`): the shapes are axisymmetric, so turning the nodes is unnecessary.
// Atom types: 1 dark bead, 2 wall, 3 light (band) bead, 4 tracer.
// Sequence (as `tumbler sim`, fill.h / run.h): settle without rotation in chunks of 0.01 s
// until the kinetic energy (translational + rotational) per particle is below m v_s^2 / 2
// after at least the free-fall time of the inserted column, or until settle_max_time; the
// step count is printed to rotation_start.txt; dark beads with z1 < z < z2 become type 3; the
// wall starts turning; the timestep is reset to 0 and a dump is written every
// snapshot_interval of rotation (and the final state), for run_time() of rotation.
// Rough walls are refused (InputError): a LIGGGHTS mesh is smooth, and the frozen monolayer
// of wall beads is not exported yet.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tumbler/sim/scene.h"

namespace tumbler::sim {

struct LiggghtsExportOptions {
  std::filesystem::path output_dir;   // DIR (created if missing; files in it are replaced)
  int ranks = 2;                      // MPI ranks in run.sh (>= 1)
  double mesh_edge = 0.0;             // wall facet edge, m; 0: 0.7 d (the peers' 1.4 mm at d = 2 mm)
  std::string liggghts = "liggghts";  // the LIGGGHTS binary run.sh calls
  bool IsValid(std::string* why) const;
};

struct LiggghtsExportSummary {
  std::filesystem::path deck;                // DIR/in.tumbler
  std::vector<std::filesystem::path> files;  // everything written
  int particles = 0;                         // beads + tracer
  std::size_t wall_triangles = 0;
  double dt = 0.0;                      // s
  std::int64_t settle_chunk_steps = 0;  // steps per settling check (0.01 s)
  std::int64_t settle_min_chunks = 0, settle_max_chunks = 0;
  std::int64_t rotation_steps = 0;   // after settling
  std::int64_t snapshot_every = 0;   // steps between dumps
  double omega = 0.0;                // rad/s about +z
  std::string contact;               // ContactParams::Describe()
  std::vector<std::string> effects;  // what the deck switches on
  std::vector<std::string> warnings;
};

// Writes DIR/. Throws InputError for an explicit (non-tumbler) scene, a rough wall, bad
// options, or an unwritable folder. Every file is written through AtomicFile.
LiggghtsExportSummary ExportLiggghts(const Scene& scene, const LiggghtsExportOptions& options);

}  // namespace tumbler::sim
