// End to end through Debian's LIGGGHTS: `tumbler export liggghts` a tiny rotating-sphere scene,
// run the deck on 2 MPI ranks, `tumbler import liggghts` the dumps, and check the H5MD file
// against independent truth: the particle count tumbler's fill rule gives, every bead inside
// the sphere, snapshot times k * interval from the start of rotation, the settled level of the
// core geometry (free surface for the fill fraction), the band assigned by z at the start of
// rotation, and the bottom layer carried along +x by the wall turning about +z.
// Skips (GTEST_SKIP) only when liggghts or mpirun is not installed (scripts/setup.sh installs
// them).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"

namespace tumbler {
namespace {

namespace fs = std::filesystem;
using testing::RunCli;

bool Have(const char* program) {
  return std::system((std::string("command -v ") + program + " >/dev/null 2>&1").c_str()) == 0;
}

constexpr double kD = 0.025;  // tumbler diameter, m
constexpr double kd = 0.002;  // bead diameter, m
constexpr double kFill = 0.30;
constexpr double kPhi = 0.6;
constexpr double kRpm = 30.0;
constexpr double kSnap = 0.025;  // s
constexpr double kDuration = 0.1;
constexpr double kBand1 = -0.004, kBand2 = 0.001;

const char* kScene = R"(# tiny rotating sphere for the LIGGGHTS round trip
gravity = [0.0, -9.81, 0.0]
seed = 11
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.025
wall = "smooth"
rpm = 30.0
fill = 0.30
[particles]
diameter = 0.002
band = [-0.004, 0.001]
[fill]
packing_fraction = 0.6
settle_speed = 0.02
settle_max_time = 0.3
[integration]
steps_per_collision = 10
duration = 0.1
[output]
snapshot_interval = 0.025
)";

// The imported run's beads: inside the wall at d, the band's light beads exactly those in
// [z1, z2] at the rotation start, the settled surface near the core geometry's level, the bottom
// layer turning with the wall.
void ExpectImportedRunIsPhysical(const StoreReader& r) {
  const double R = kD / 2;
  const Frame first = r.ReadFrame(0);
  const Frame last = r.ReadFrame(4);
  int light = 0, in_band = 0;
  for (const Frame* f : {&first, &last}) {
    for (std::size_t i = 0; i < f->particles(); ++i) {
      const double x = f->position[3 * i], y = f->position[3 * i + 1], z = f->position[3 * i + 2];
      ASSERT_LT(std::sqrt(x * x + y * y + z * z), R - kd / 2 + 0.05 * kd) << "bead " << i << " outside the wall";
      ASSERT_NEAR(f->diameter[i], kd, 1e-12);
    }
  }
  // The band: light beads are exactly those with z1 < z < z2 when the rotation started.
  for (std::size_t i = 0; i < first.particles(); ++i) {
    const double z = first.position[3 * i + 2];
    in_band += (kBand1 < z && z < kBand2);
    light += first.species[i] == 1;
    EXPECT_EQ(first.species[i], last.species[i]);
  }
  EXPECT_GT(light, 20);
  EXPECT_EQ(light, in_band);

  // Settled level at the start of rotation vs the core geometry's h for f = 0.3 (the bed packs
  // at ~phi, so the surface sits within a couple of bead diameters of h).
  FreeSurfaceOptions fo;
  fo.fill = kFill;
  const double h = SolveFreeSurface(Tumbler::Sphere(kD), fo).level;
  double top = -1.0;
  for (std::size_t i = 0; i < first.particles(); ++i) {
    if (std::abs(first.position[3 * i]) < R / 3 && std::abs(first.position[3 * i + 2]) < R / 3)
      top = std::max(top, first.position[3 * i + 1] + kd / 2);
  }
  EXPECT_NEAR(top, h, 2.0 * kd) << "settled surface vs core geometry level";

  // The wall turns about +z: at the bottom (y = -R) its surface velocity is +omega R x^. After
  // 0.1 s the bottom layer moves with it (between 30 % and 110 % of omega (R - d/2)).
  const double omega = kRpm * 2.0 * M_PI / 60.0;
  double vx = 0.0;
  int nb = 0;
  for (std::size_t i = 0; i < last.particles(); ++i) {
    const double x = last.position[3 * i], y = last.position[3 * i + 1], z = last.position[3 * i + 2];
    if (std::sqrt(x * x + y * y + z * z) > R - 1.5 * kd && y < -0.8 * R) {
      vx += last.velocity[3 * i];
      ++nb;
    }
  }
  ASSERT_GT(nb, 3);
  vx /= nb;
  EXPECT_GT(vx, 0.3 * omega * (R - kd / 2));
  EXPECT_LT(vx, 1.1 * omega * (R - kd / 2));
}

// The imported file through `tumbler info` and `tumbler observe`, like any tumbler run.
void ExpectObservedLikeAnyRun(const fs::path& dir) {
  // Same file through `tumbler info` (another reader of the store).
  const auto info = RunCli("info '" + (dir / "run.h5").string() + "' --json");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_NE(info.out.find("LIGGGHTS"), std::string::npos);

  // ... and observed like any tumbler run (the tumbler from the keys import wrote): the band
  // of light beads at rotation 0 sits inside the scene's band [z1, z2], the free surface has
  // a finite angle.
  const auto obs = RunCli("observe '" + (dir / "run.h5").string() + "' -o '" + (dir / "obs.h5").string() +
                          "' --band-rotations 0 --repose --json");
  ASSERT_EQ(obs.exit_code, 0) << obs.err;
  const StoreReader ro(dir / "obs.h5");
  ASSERT_TRUE(ro.has_table("band"));
  const ObservationTable band = ro.ReadTable("band");
  ASSERT_EQ(band.rows(), 1u);
  EXPECT_GT(band.Real("center")[0], kBand1);
  EXPECT_LT(band.Real("center")[0], kBand2);
  ASSERT_TRUE(ro.has_table("free_surface"));
  const ObservationTable surface = ro.ReadTable("free_surface");
  for (double a : surface.Real("angle")) {
    EXPECT_TRUE(std::isfinite(a));
    EXPECT_LT(std::abs(a), 1.0);  // rad
  }
}

TEST(LiggghtsRoundTrip, ExportRunImportOnTwoRanks) {
  if (!Have("liggghts") || !Have("mpirun")) {
    GTEST_SKIP() << "liggghts or mpirun not installed (bash scripts/setup.sh installs liggghts and openmpi-bin)";
  }
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "liggghts_roundtrip";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "tiny.toml") << kScene;

  const auto ex = RunCli("export liggghts '" + (dir / "tiny.toml").string() + "' -o '" + (dir / "run").string() +
                         "' --ranks 2 --json");
  ASSERT_EQ(ex.exit_code, 0) << ex.err;
  const auto ej = nlohmann::json::parse(ex.out);
  // N = round(f phi V / V_bead) = round(f phi (D/d)^3).
  const int n_expected = static_cast<int>(std::lround(kFill * kPhi * std::pow(kD / kd, 3)));
  EXPECT_EQ(ej["particles"].get<int>(), n_expected);
  EXPECT_NEAR(ej["dt"].get<double>(), 1e-5, 1e-18);
  EXPECT_EQ(ej["rotation_steps"].get<long>(), 10000);
  EXPECT_EQ(ej["snapshot_every"].get<long>(), 2500);
  for (const char* f :
       {"in.tumbler", "particles.data", "tumbler_wall.stl", "run.sh", "scene.toml", "tumbler_export.json"})
    EXPECT_TRUE(fs::exists(dir / "run" / f)) << f;

  const std::string run = "cd '" + (dir / "run").string() +
                          "' && NP=2 MPIRUN_FLAGS=--oversubscribe timeout 600 sh run.sh > liggghts.out 2>&1";
  ASSERT_EQ(std::system(run.c_str()), 0) << testing::Slurp(dir / "run" / "liggghts.out").substr(0, 4000);

  const auto im = RunCli("import liggghts '" + (dir / "run").string() + "'/dump.*.liggghts -o '" +
                         (dir / "run.h5").string() + "' --json");
  ASSERT_EQ(im.exit_code, 0) << im.err;
  const auto ij = nlohmann::json::parse(im.out);
  EXPECT_EQ(ij["frames"].get<int>(), 5);
  EXPECT_EQ(ij["particles"].get<int>(), n_expected);

  const StoreReader r(dir / "run.h5");
  EXPECT_EQ(r.meta().kind, FileKind::kSimulation);
  EXPECT_EQ(r.meta().source, kScene);
  EXPECT_EQ(r.meta().extra.at("engine"), "LIGGGHTS");
  ASSERT_EQ(r.frame_count(), 5u);
  ASSERT_EQ(r.particle_count(), static_cast<std::size_t>(n_expected));
  const auto times = r.times();
  const auto steps = r.steps();
  const long settle = static_cast<long>(*r.meta().extra.at("rotation_start_step").Integer());
  EXPECT_GT(settle, 0);
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_NEAR(times[k], k * kSnap, 1e-12);
    EXPECT_EQ(steps[k], settle + static_cast<long>(k) * 2500);
  }

  ExpectImportedRunIsPhysical(r);
  ExpectObservedLikeAnyRun(dir);
}

TEST(LiggghtsCli, ExportRefusesExplicitScenesAndImportNamesTheFile) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "liggghts_cli";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "bad.dump") << "ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\nx\n";
  const auto im =
      RunCli("import liggghts '" + (dir / "bad.dump").string() + "' -o '" + (dir / "o.h5").string() + "' --dt 1e-5");
  EXPECT_EQ(im.exit_code, 2);
  EXPECT_NE(im.err.find("bad.dump:4: expected the number of atoms"), std::string::npos) << im.err;
  EXPECT_FALSE(fs::exists(dir / "o.h5"));
  const auto ex = RunCli("export liggghts '" + std::string(TUMBLER_SOURCE_DIR) +
                         "/data_samples/two_spheres.toml' -o '" + (dir / "x").string() + "'");
  EXPECT_EQ(ex.exit_code, 2);
  EXPECT_NE(ex.err.find("expected a tumbler scene"), std::string::npos) << ex.err;
}

}  // namespace
}  // namespace tumbler
