#include "tumbler/sim/liggghts_export.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/one_line.h"
#include "tumbler/core/version.h"
#include "tumbler/sim/fill.h"
#include "tumbler/sim/stl_mesh.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

// A value as one POSIX shell word: single-quoted, a quote inside as '\'' (nothing in it is
// expanded: no $, no backticks, no splitting at spaces).
std::string ShellQuote(const std::string& v) {
  std::string out = "'";
  for (char c : v) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// "v11 v12 ... v44" of a symmetric per-type-pair table: `wall` where one type is 2.
std::string PairTable(double particle, double wall) {
  std::string s;
  for (int i = 1; i <= 4; ++i)
    for (int j = 1; j <= 4; ++j) s += fmt::format(" {:.10g}", (i == 2 || j == 2) ? wall : particle);
  return s;
}

}  // namespace

bool LiggghtsExportOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (output_dir.empty()) return fail("-o: expected an output folder DIR");
  if (ranks < 1) return fail(fmt::format("--ranks: expected an integer >= 1, got {}", ranks));
  if (!(mesh_edge >= 0.0) || !std::isfinite(mesh_edge))
    return fail(fmt::format("--mesh-edge: expected a length >= 0 m (0: 0.7 d), got {:g}", mesh_edge));
  if (liggghts.empty()) return fail("--liggghts: expected the LIGGGHTS binary name");
  return true;
}

namespace {

// Only tumbler scenes with a smooth wall and the Cundall-Strack law have a LIGGGHTS twin.
void CheckExportable(const Scene& scene) {
  if (!scene.tumbler) {
    throw InputError(
        fmt::format("{}: export liggghts: expected a tumbler scene ([tumbler] table); explicit "
                    "[[particle]]/[[wall]] scenes are not exported",
                    scene.source_name));
  }
  if (scene.tumbler->wall == WallSurface::kRough) {
    throw InputError(
        fmt::format("{}: [tumbler] wall: export liggghts supports \"smooth\" walls (a LIGGGHTS mesh "
                    "wall is smooth; the frozen monolayer of a rough wall is not exported), got "
                    "\"rough\"",
                    scene.source_name));
  }
  if (scene.material.tangential_law != TangentialLaw::kCundallStrack) {
    throw InputError(
        fmt::format("{}: [material] tangential_law: export liggghts supports \"cundall-strack\" "
                    "(LIGGGHTS `tangential history`); LIGGGHTS has no \"{}\" law",
                    scene.source_name, ToString(scene.material.tangential_law)));
  }
}

// particles.data: the initial beads, the same as `tumbler sim` builds (tracers are type 4).
std::string DataFileText(const Scene& scene, const BuiltScene& built, double r_max, double W) {
  const Model& m = built.model;
  const double rho = scene.material.density;
  const double hx = 1.05 * r_max, hz = 1.05 * W;
  std::string data = fmt::format(
      "LIGGGHTS data file: initial beads of {} (tumbler export liggghts, tumbler {})\n\n{} atoms\n4 atom types\n\n"
      "{:.9g} {:.9g} xlo xhi\n{:.9g} {:.9g} ylo yhi\n{:.9g} {:.9g} zlo zhi\n\nAtoms\n\n",
      OneLine(scene.source_name), kVersion, built.n_bed, -hx, hx, -hx, hx, -hz, hz);
  for (int i = 0; i < built.n_bed; ++i) {
    const int type = m.species[i] == kSpeciesTracer ? 4 : 1;
    data += fmt::format("{} {} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}\n", i + 1, type, 2.0 * m.radius[i], rho,
                        built.x0[3 * i], built.x0[3 * i + 1], built.x0[3 * i + 2]);
  }
  return data;
}

// Settling chunks and thresholds, rotation and snapshot steps, as run.cpp / fill.cpp count
// them; returns the settling threshold (J per particle).
double CountSteps(const Scene& scene, const BuiltScene& built, LiggghtsExportSummary& sum) {
  const double d = scene.bed.diameter;
  const double rho = scene.material.density;
  const double dt = scene.integration.dt;
  const double g = std::max(1e-12, scene.gravity.norm());
  sum.settle_chunk_steps = std::max<std::int64_t>(1, std::llround(0.01 / dt));
  const double chunk_time = static_cast<double>(sum.settle_chunk_steps) * dt;
  const double t_min = std::sqrt(2.0 * (built.fall_height + d) / g);
  const double t_max = std::max(scene.fill.settle_max_time, t_min);
  sum.settle_min_chunks = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(t_min / chunk_time - 1e-9)));
  sum.settle_max_chunks =
      std::max<std::int64_t>(sum.settle_min_chunks, static_cast<std::int64_t>(std::ceil(t_max / chunk_time - 1e-9)));
  const double bead_mass = SphereMass(rho, d);
  const double threshold = 0.5 * bead_mass * scene.fill.settle_speed * scene.fill.settle_speed;
  sum.rotation_steps = std::max<std::int64_t>(1, std::llround(scene.run_time() / dt));
  sum.snapshot_every = scene.output.snapshot_interval
                           ? std::max<std::int64_t>(1, std::llround(*scene.output.snapshot_interval / dt))
                           : sum.rotation_steps;

  return threshold;
}

// in.tumbler: the LIGGGHTS 3.8 deck (contact tables, mesh wall, settling loop, band, rotation).
std::string DeckText(const Scene& scene, const BuiltScene& built, const LiggghtsExportSummary& sum, double threshold) {
  const TumblerSpec& t = *scene.tumbler;
  const Model& m = built.model;
  const double dt = scene.integration.dt;
  const double g = std::max(1e-12, scene.gravity.norm());
  const ContactLaw& pp = scene.contact.particle;
  const ContactLaw& pw = scene.contact.wall;
  const Eigen::Vector3d gdir =
      scene.gravity.norm() > 0 ? Eigen::Vector3d(scene.gravity / g) : Eigen::Vector3d(0, -1, 0);
  std::string deck;
  auto add = [&deck](const std::string& s) {
    deck += s;
    deck += '\n';
  };
  add(fmt::format("# in.tumbler -- LIGGGHTS 3.8 deck for the scene {}, written by `tumbler export liggghts`",
                  OneLine(scene.source_name)));
  add(fmt::format("# (tumbler {}). Run: bash run.sh   (or: mpirun -np N liggghts -in in.tumbler)", kVersion));
  add("# Tumbler coordinates: rotation axis z through the origin, gravity along -y. SI units.");
  add("# Atom types: 1 dark bead, 2 wall, 3 light (band) bead, 4 tracer.");
  add(fmt::format("# Contact, the same numbers as `tumbler sim`: {}", sum.contact));
  add("# LIGGGHTS hooke/stiffness: F_n = kn*delta - m_eff*gamman*v_n, so gamman = 2*gamma_n (1/s);");
  add("# Cundall-Strack tangential spring kt with the Coulomb cap mu*|F_n|, no tangential dashpot.");
  add("");
  add("atom_style    granular");
  add("atom_modify   map array");
  add("boundary      f f f");
  add("newton        off");
  add("communicate   single vel yes");
  add("units         si");
  add("read_data     particles.data");
  add(fmt::format("neighbor      {:.10g} bin", m.skin));
  add("neigh_modify  delay 0");
  add("");
  add(fmt::format("fix m1 all property/global kn peratomtypepair 4{}", PairTable(pp.stiffness, pw.stiffness)));
  add(fmt::format("fix m2 all property/global kt peratomtypepair 4{}",
                  PairTable(pp.tangential_stiffness, pw.tangential_stiffness)));
  add(fmt::format("fix m3 all property/global gamman peratomtypepair 4{}",
                  PairTable(2.0 * pp.damping, 2.0 * pw.damping)));
  add(fmt::format("fix m4 all property/global gammat peratomtypepair 4{}", PairTable(0.0, 0.0)));
  add(fmt::format("fix m5 all property/global coefficientFriction peratomtypepair 4{}",
                  PairTable(pp.friction, pw.friction)));
  add("pair_style gran model hooke/stiffness tangential history tangential_damping off");
  add("pair_coeff * *");
  add(fmt::format("fix grav all gravity {:.10g} vector {:.10g} {:.10g} {:.10g}", g, gdir.x(), gdir.y(), gdir.z()));
  add("");
  add(fmt::format("# the wall: {} ({} triangles), still during the settling", ToString(t.geometry.shape),
                  sum.wall_triangles));
  add("fix tumbler all mesh/surface file tumbler_wall.stl type 2");
  add("fix wall all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes tumbler "
      "tangential_damping off");
  add("fix integr all nve/sphere");
  add("compute rke all erotate/sphere");
  add("thermo_style  custom step atoms ke c_rke cpu");
  add(fmt::format("thermo        {}", sum.settle_chunk_steps));
  add("thermo_modify norm no");
  add(fmt::format("timestep      {:.10g}", dt));
  add("");
  add("# ---- settling (as tumbler: chunks of 0.01 s; KE per particle below m v_s^2/2 after the fall time)");
  add(fmt::format("variable kepp equal (ke+c_rke)/atoms"));
  add(fmt::format("variable ic loop {}", sum.settle_max_chunks));
  add("label settle");
  add(fmt::format("run {}", sum.settle_chunk_steps));
  add(fmt::format("if \"${{ic}} >= {} && ${{kepp}} < {:.10g}\" then \"jump SELF settled\"", sum.settle_min_chunks,
                  threshold));
  add("next ic");
  add("jump SELF settle");
  add("label settled");
  add("variable settle_steps equal step");
  add("print \"${settle_steps}\" file rotation_start.txt");
  if (scene.bed.has_band()) {
    add("");
    add(fmt::format("# ---- the band: dark beads with {:.10g} < z < {:.10g} m become light (type 3)",
                    *scene.bed.band_z1, *scene.bed.band_z2));
    add(fmt::format("region band block INF INF INF INF {:.10g} {:.10g} units box", *scene.bed.band_z1,
                    *scene.bed.band_z2));
    add("group inband region band");
    add("group dark type 1");
    add("group light intersect inband dark");
    add("set group light type 3");
  }
  add("");
  add(fmt::format("# ---- rotation: {:.10g} rpm about +z for {:.10g} s ({} steps); dumps every {} steps", t.rpm,
                  scene.run_time(), sum.rotation_steps, sum.snapshot_every));
  add("unfix wall");
  add("unfix tumbler");
  add(
      fmt::format("fix tumbler all mesh/surface file tumbler_wall.stl type 2 surface_ang_vel origin 0. 0. 0. axis 0. "
                  "0. 1. omega {:.10g}",
                  sum.omega));
  add("fix wall all wall/gran model hooke/stiffness tangential history mesh n_meshes 1 meshes tumbler "
      "tangential_damping off");
  add("reset_timestep 0");
  add(fmt::format("thermo        {}",
                  std::max<std::int64_t>(1, std::min(sum.rotation_steps, sum.settle_chunk_steps * 10))));
  const std::string columns = "id type x y z vx vy vz omegax omegay omegaz radius";
  add(fmt::format("dump snap all custom {} dump.*.liggghts {}", sum.snapshot_every, columns));
  add("dump_modify snap sort id");
  add(fmt::format("run {}", sum.rotation_steps));
  if (sum.rotation_steps % sum.snapshot_every != 0) {
    add(fmt::format("write_dump all custom dump.*.liggghts {} modify sort id", columns));
  }
  return deck;
}

// run.sh: LIGGGHTS under MPI with the options' ranks and binary.
std::string RunScriptText(const LiggghtsExportOptions& options) {
  std::string run =
      "#!/bin/sh\n# Runs the exported scene with LIGGGHTS under MPI; then, from this folder:\n"
      "#   tumbler import liggghts dump.*.liggghts -o RUN.h5\n"
      "set -e\ncd \"$(dirname \"$0\")\"\n";
  run += fmt::format(
      "NP=${{NP:-{}}}\nexec mpirun --allow-run-as-root ${{MPIRUN_FLAGS:-}} -np \"$NP\" {} -in in.tumbler \"$@\"\n",
      options.ranks, ShellQuote(options.liggghts));
  return run;
}

}  // namespace

LiggghtsExportSummary ExportLiggghts(const Scene& scene, const LiggghtsExportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  CheckExportable(scene);
  const TumblerSpec& t = *scene.tumbler;
  const fs::path dir = options.output_dir;
  // Every file is made first and they appear together; a folder this export created is removed
  // again if anything fails.
  OutputBatch out;
  out.CreateFolder(dir);

  LiggghtsExportSummary sum;
  const BuiltScene built = BuildScene(scene, 1);  // the same initial beads as `tumbler sim`
  const double d = scene.bed.diameter;
  const double dt = scene.integration.dt;
  const Tumbler tumbler(t.geometry);
  sum.particles = built.n_bed;
  sum.dt = dt;
  sum.omega = t.omega();
  sum.contact = scene.contact.Describe();
  sum.warnings = scene.contact.warnings;

  WallMeshOptions mo;
  mo.edge = options.mesh_edge > 0.0 ? options.mesh_edge : 0.7 * d;
  const TriangleMesh mesh = MeshTumblerWall(tumbler, mo);
  sum.wall_triangles = mesh.triangles.size();
  out.Add(dir / "tumbler_wall.stl", AsciiStlText(mesh, "tumbler"));
  sum.files.push_back(dir / "tumbler_wall.stl");
  out.Add(dir / "particles.data", DataFileText(scene, built, tumbler.max_radius(), tumbler.half_width()));
  sum.files.push_back(dir / "particles.data");
  const double threshold = CountSteps(scene, built, sum);
  out.Add(dir / "in.tumbler", DeckText(scene, built, sum, threshold));
  sum.deck = dir / "in.tumbler";
  sum.files.push_back(sum.deck);
  out.Add(dir / "run.sh", RunScriptText(options), /*executable=*/true);
  sum.files.push_back(dir / "run.sh");
  out.Add(dir / "scene.toml", scene.source_text);
  sum.files.push_back(dir / "scene.toml");

  sum.effects = built.effects;
  sum.effects.push_back("snapshots");
  sum.effects.push_back("engine: LIGGGHTS");
  sum.effects.push_back("liggghts: hooke/stiffness tangential history, mesh wall (surface_ang_vel)");
  nlohmann::json info = {
      {"tool", "tumbler export liggghts"},
      {"tumbler_version", kVersion},
      {"scene_name", scene.source_name},
      {"dt", dt},
      {"settle_chunk_steps", sum.settle_chunk_steps},
      {"settle_min_chunks", sum.settle_min_chunks},
      {"settle_max_chunks", sum.settle_max_chunks},
      {"settle_threshold", threshold},
      {"rotation_steps", sum.rotation_steps},
      {"snapshot_every", sum.snapshot_every},
      {"omega", sum.omega},
      {"particles", sum.particles},
      {"wall_triangles", sum.wall_triangles},
      {"ranks", options.ranks},
      {"contact", sum.contact},
      {"effects", sum.effects},
      {"types", {{"1", "dark"}, {"2", "wall"}, {"3", "light"}, {"4", "tracer"}}},
  };
  out.Add(dir / "tumbler_export.json", info.dump(2) + "\n");
  sum.files.push_back(dir / "tumbler_export.json");
  out.Commit();
  return sum;
}

}  // namespace tumbler::sim
