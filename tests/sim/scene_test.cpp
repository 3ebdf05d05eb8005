// Scene loader: both scene layouts (docs/scenes.md) parse into typed values; every mistake is one
// InputError naming file, line, key and what was expected.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

using ::testing::HasSubstr;

// An explicit (validation) scene.
const char* kExplicit = R"(gravity = [0.0, -9.81, 0.0]
[material]            # shared by particle–particle and particle–wall contacts unless overridden
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4  # k_n and damping follow from it (paper, appendix B); or give stiffness/damping
[integration]
dt = 2e-6             # or steps_per_collision = 50
duration = 0.01       # s; or rotations = 3 when there is a tumbler
[[particle]]
position = [0.0, 0.0, 0.0]
velocity = [0.5, 0.0, 0.0]
angular_velocity = [0.0, 0.0, 0.0]
diameter = 0.002
[[wall]]
type = "plane"
point = [0.0, -0.001, 0.0]
normal = [0.0, 1.0, 0.0]
[output]
snapshot_interval = 1e-4   # s, H5MD snapshots
)";

// A tumbler scene.
const char* kTumbler = R"(gravity = [0.0, -9.81, 0.0]
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"          # sphere | double-cone | cylinder
diameter = 0.04           # double cone: equator_diameter, pole_diameter, width
wall = "smooth"           # smooth | rough (a monolayer of fixed particles)
rpm = 30.0
fill = 0.30               # fraction of the tumbler volume occupied by the bed
[particles]
diameter = 0.002
band = [-0.010, -0.004]   # optional: particles with z1 < z < z2 at the start are "light"
tracer_diameter = 0.003   # optional: one tracer particle
[integration]
steps_per_collision = 50
rotations = 3.0           # after filling and settling
[observe]                 # each entry switches an observer on; absent = not computed
passes = true
residence = true
repose = true
field = { bin = 1.3, every = 100 }   # bin width in particle diameters, sampling interval in steps
band_rotations = [0, 1, 2, 3]
sections = [0.0, 0.01]    # x offsets of yz cut planes, m
[output]
snapshot_interval = 0.05  # s
checkpoint_interval = 1.0 # s
)";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// The message of the InputError ParseScene throws ("" if none).
std::string ErrorOf(const std::string& text) {
  try {
    ParseScene(text, "scene.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, ExplicitSceneOfDesignParses) {
  const Scene s = ParseScene(kExplicit, "scene.toml");
  EXPECT_FALSE(s.is_tumbler());
  EXPECT_EQ(s.source_text, kExplicit);
  EXPECT_EQ(s.source_name, "scene.toml");
  EXPECT_DOUBLE_EQ(s.gravity.y(), -9.81);
  EXPECT_DOUBLE_EQ(s.material.density, 1308.0);
  ASSERT_EQ(s.particles.size(), 1u);
  EXPECT_DOUBLE_EQ(s.particles[0].velocity.x(), 0.5);
  EXPECT_DOUBLE_EQ(s.particles[0].diameter, 0.002);
  EXPECT_EQ(s.particles[0].line, 10);
  ASSERT_EQ(s.walls.size(), 1u);
  EXPECT_EQ(s.walls[0].kind, WallKind::kPlane);
  EXPECT_DOUBLE_EQ(s.walls[0].point.y(), -0.001);
  EXPECT_DOUBLE_EQ(s.integration.dt, 2e-6);
  EXPECT_DOUBLE_EQ(s.run_time(), 0.01);
  EXPECT_DOUBLE_EQ(*s.output.snapshot_interval, 1e-4);
  EXPECT_FALSE(s.output.checkpoint_interval.has_value());
  EXPECT_NEAR(s.contact.particle.stiffness, 2709.06, 0.05);
  EXPECT_DOUBLE_EQ(s.reference_diameter, 0.002);
}

TEST(Scene, TumblerSceneOfDesignParses) {
  const Scene s = ParseScene(kTumbler, "scene.toml");
  ASSERT_TRUE(s.is_tumbler());
  EXPECT_EQ(s.tumbler->geometry.shape, TumblerShape::kSphere);
  EXPECT_DOUBLE_EQ(s.tumbler->geometry.diameter, 0.04);
  EXPECT_EQ(s.tumbler->wall, WallSurface::kSmooth);
  EXPECT_NEAR(s.tumbler->omega(), std::numbers::pi, 1e-12);  // 30 rpm = pi rad/s
  EXPECT_DOUBLE_EQ(s.tumbler->fill, 0.3);
  EXPECT_DOUBLE_EQ(s.bed.diameter, 0.002);
  EXPECT_DOUBLE_EQ(*s.bed.band_z1, -0.010);
  EXPECT_DOUBLE_EQ(*s.bed.band_z2, -0.004);
  EXPECT_DOUBLE_EQ(*s.bed.tracer_diameter, 0.003);
  EXPECT_DOUBLE_EQ(s.integration.dt, 1e-4 / 50);  // Table I: 2e-6 s
  EXPECT_DOUBLE_EQ(s.run_time(), 6.0);            // 3 rotations at 30 rpm
  EXPECT_TRUE(s.observe.passes);
  EXPECT_TRUE(s.observe.residence);
  EXPECT_TRUE(s.observe.repose);
  ASSERT_TRUE(s.observe.field.has_value());
  EXPECT_EQ(s.observe.field->every, 100);
  EXPECT_EQ(s.observe.band_rotations.size(), 4u);
  EXPECT_EQ(s.observe.sections.size(), 2u);
  EXPECT_DOUBLE_EQ(*s.output.checkpoint_interval, 1.0);
  EXPECT_DOUBLE_EQ(s.fill.packing_fraction, 0.6);  // default
  EXPECT_DOUBLE_EQ(s.reference_diameter, 0.002);   // the beads, not the 3 mm tracer
  // N = f phi V / Vp = 0.3 * 0.6 * (0.04/0.002)^3 = 0.18 * 8000 = 1440
  EXPECT_EQ(BedParticleCount(s), 1440u);
}

TEST(Scene, CurvedWallsAndDoubleCone) {
  std::string t = kExplicit;
  t = Replace(t, "type = \"plane\"\npoint = [0.0, -0.001, 0.0]\nnormal = [0.0, 1.0, 0.0]",
              "type = \"sphere\"\ndiameter = 0.02\nrpm = 10.0\n[[wall]]\ntype = \"double-cone\"\n"
              "equator_diameter = 0.12\npole_diameter = 0.025\nwidth = 0.15\n[[wall]]\n"
              "type = \"cylinder\"\ndiameter = 0.05\nwidth = 0.02");
  const Scene s = ParseScene(t, "scene.toml");
  ASSERT_EQ(s.walls.size(), 3u);
  EXPECT_EQ(s.walls[0].kind, WallKind::kSphere);
  EXPECT_DOUBLE_EQ(s.walls[0].rpm, 10.0);
  EXPECT_EQ(s.walls[1].kind, WallKind::kDoubleCone);
  EXPECT_DOUBLE_EQ(s.walls[1].geometry.pole_diameter, 0.025);
  EXPECT_EQ(s.walls[2].kind, WallKind::kCylinder);
}

TEST(Scene, SyntaxErrorNamesTheLine) {
  const std::string msg = ErrorOf(Replace(kTumbler, "rpm = 30.0", "rpm = = 30.0"));
  EXPECT_THAT(msg, HasSubstr("scene.toml:11:"));
  EXPECT_THAT(msg, HasSubstr("syntax"));
}

TEST(Scene, UnknownKeyNamesLineAndKey) {
  const std::string msg = ErrorOf(Replace(kTumbler, "rpm = 30.0", "rpm = 30.0\nspeed = 3"));
  EXPECT_THAT(msg, HasSubstr("scene.toml:12: [tumbler] speed: unknown key"));
  const std::string top = ErrorOf(std::string(kExplicit) + "colour = \"red\"\n");
  EXPECT_THAT(top, HasSubstr("colour: unknown key"));
  // [fill] belongs to tumbler scenes only
  EXPECT_THAT(ErrorOf(std::string(kExplicit) + "[fill]\npacking_fraction = 0.5\n"), HasSubstr("fill: unknown key"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "passes = true", "passes = true\npasses2 = 1")),
              HasSubstr("[observe] passes2: unknown key"));
  // an observer that needs what the scene lacks: named, with its line
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "tracer_diameter = 0.003", "")),
              HasSubstr("[observe] residence: expected a tracer"));
}

// [observe] passes / residence: true (the defaults of observe_options.h) or a table of the
// observers' choices; wrong names and values refused with their line.
TEST(Scene, ObserverOptionsDefaultsTablesAndBadValues) {
  const Scene d = ParseScene(kTumbler, "scene.toml");
  EXPECT_DOUBLE_EQ(d.observe.passes_options.wall_band, 0.75);
  EXPECT_DOUBLE_EQ(d.observe.passes_options.tolerance, 0.25);
  EXPECT_EQ(d.observe.passes_options.tolerance_radius, ToleranceRadius::kMax);
  EXPECT_DOUBLE_EQ(d.observe.passes_options.min_stay, 0.05);
  EXPECT_EQ(d.observe.passes_options.z, StayZ::kEntry);
  EXPECT_EQ(d.observe.passes_options.wall, WallRule::kBoth);
  EXPECT_EQ(d.observe.residence_options.method, ResidenceMethod::kWall);
  const Scene t = ParseScene(
      Replace(Replace(kTumbler, "passes = true",
                      "passes = { wall_band = 1.0, tolerance = 0.4, tolerance_radius = \"local\", min_stay = 0.1, "
                      "z = \"mean\", wall = \"after\", bed_depth = 0.2, interval = 0.01 }"),
              "residence = true", "residence = { method = \"solid-body\", wall_band = 0.5 }"),
      "scene.toml");
  EXPECT_TRUE(t.observe.passes);
  EXPECT_DOUBLE_EQ(t.observe.passes_options.wall_band, 1.0);
  EXPECT_DOUBLE_EQ(t.observe.passes_options.tolerance, 0.4);
  EXPECT_EQ(t.observe.passes_options.tolerance_radius, ToleranceRadius::kLocal);
  EXPECT_DOUBLE_EQ(t.observe.passes_options.min_stay, 0.1);
  EXPECT_EQ(t.observe.passes_options.z, StayZ::kMean);
  EXPECT_EQ(t.observe.passes_options.wall, WallRule::kAfter);
  EXPECT_DOUBLE_EQ(t.observe.passes_options.bed_depth, 0.2);
  EXPECT_DOUBLE_EQ(t.observe.passes_options.interval, 0.01);
  EXPECT_TRUE(t.observe.residence);
  EXPECT_EQ(t.observe.residence_options.method, ResidenceMethod::kSolidBody);
  EXPECT_DOUBLE_EQ(t.observe.residence_options.wall_band, 0.5);
  EXPECT_FALSE(ParseScene(Replace(kTumbler, "passes = true", "passes = false"), "scene.toml").observe.passes);
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "passes = true", "passes = { z = \"middle\" }")),
              HasSubstr("[observe.passes] z: expected \"entry\" | \"mean\" | \"exit\", got \"middle\""));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "passes = true", "passes = { wall_band = -1 }")),
              HasSubstr("[observe.passes] wall_band: expected a positive number"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "passes = true", "passes = { tolerence = 0.3 }")),
              HasSubstr("[observe.passes] tolerence: unknown key"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "passes = true", "passes = 3")),
              HasSubstr("[observe] passes: expected true, false or a table of options"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "residence = true", "residence = { method = \"video\" }")),
              HasSubstr("[observe.residence] method: expected \"wall\" | \"solid-body\", got \"video\""));
}

TEST(Scene, RestitutionOutsideRange) {
  EXPECT_EQ(ErrorOf(Replace(kTumbler, "restitution = 0.87", "restitution = 1.3")),
            "scene.toml:5: [material] restitution: expected a number in (0, 1], got 1.3");
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "restitution = 0.87", "restitution = 0.0")),
              HasSubstr("scene.toml:5: [material] restitution: expected a number in (0, 1], got 0"));
}

// The tangential law: Cundall-Strack by default, appendix B's slip-direction form on request
// (recorded in the built scene's effects), anything else refused with its line.
TEST(Scene, TangentialLawDefaultChoiceAndBadValue) {
  EXPECT_EQ(ParseScene(kTumbler, "scene.toml").material.tangential_law, TangentialLaw::kCundallStrack);
  const std::string sd =
      Replace(kTumbler, "collision_time = 1e-4", "collision_time = 1e-4\ntangential_law = \"slip-direction\"");
  EXPECT_EQ(ParseScene(sd, "scene.toml").material.tangential_law, TangentialLaw::kSlipDirection);
  EXPECT_EQ(
      ErrorOf(Replace(kTumbler, "collision_time = 1e-4", "collision_time = 1e-4\ntangential_law = \"coulomb\"")),
      "scene.toml:7: [material] tangential_law: expected \"cundall-strack\" or \"slip-direction\", got \"coulomb\"");
}

TEST(Scene, NegativeDiameter) {
  EXPECT_EQ(ErrorOf(Replace(kTumbler, "diameter = 0.002", "diameter = -0.002")),
            "scene.toml:14: [particles] diameter: expected a positive number (m), got -0.002");
  EXPECT_THAT(ErrorOf(Replace(kExplicit, "diameter = 0.002", "diameter = -0.002")),
              HasSubstr("scene.toml:14: [particle] diameter: expected a positive number"));
}

TEST(Scene, TimeStepNotBelowCollisionTime) {
  const std::string msg = ErrorOf(Replace(kExplicit, "dt = 2e-6", "dt = 2e-5"));
  EXPECT_THAT(msg, HasSubstr("scene.toml:8: [integration] dt: expected a time step below the "
                             "collision time / 5 = 2e-05 s"));
  EXPECT_THAT(ErrorOf(Replace(kExplicit, "dt = 2e-6", "dt = 1e-4")), HasSubstr("[integration] dt"));
  // just below t_c/5 is accepted
  EXPECT_EQ(ErrorOf(Replace(kExplicit, "dt = 2e-6", "dt = 1.9e-5")), "");
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "steps_per_collision = 50", "steps_per_collision = 4")),
              HasSubstr("[integration] steps_per_collision: expected a number in (5, 10000], got 4"));
}

TEST(Scene, MissingKeysAndWrongTypes) {
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "density = 1308.0\n", "")),
              HasSubstr("scene.toml:2: [material]: missing required key 'density'"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "fill = 0.30 ", "#")), HasSubstr("[tumbler]: missing required key 'fill'"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "rpm = 30.0", "rpm = \"fast\"")),
              HasSubstr("scene.toml:11: [tumbler] rpm: expected a number (rev/min), got a string"));
  EXPECT_THAT(ErrorOf(Replace(kExplicit, "position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0]")),
              HasSubstr("scene.toml:11: [particle] position: expected an array of 3 numbers (m), got 2"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "shape = \"sphere\"", "shape = \"cube\"")),
              HasSubstr("scene.toml:8: [tumbler] shape: expected one of"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "wall = \"smooth\"", "wall = \"sticky\"")),
              HasSubstr("[tumbler] wall: expected \"smooth\" or \"rough\""));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "collision_time = 1e-4\n", "")), HasSubstr("[material]"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "rotations = 3.0", "duration = 1.0\nrotations = 3.0")),
              HasSubstr("give either duration or rotations"));
  EXPECT_THAT(ErrorOf(Replace(kExplicit, "duration = 0.01", "rotations = 2")),
              HasSubstr("rotations needs a [tumbler]"));
  EXPECT_THAT(ErrorOf(Replace(kTumbler, "band = [-0.010, -0.004]", "band = [-0.004, -0.010]")),
              HasSubstr("[particles] band: expected [z1, z2] with z1 < z2"));
}

TEST(Scene, ParticleOutsideTheWalls) {
  EXPECT_THAT(ErrorOf(Replace(kExplicit, "position = [0.0, 0.0, 0.0]", "position = [0.0, -0.01, 0.0]")),
              HasSubstr("scene.toml:10: [[particle]] position: [0, -0.01, 0] is outside the plane "
                        "wall given at line 15"));
  std::string sphere = Replace(kExplicit, "type = \"plane\"\npoint = [0.0, -0.001, 0.0]\nnormal = [0.0, 1.0, 0.0]",
                               "type = \"sphere\"\ndiameter = 0.02");
  EXPECT_EQ(ErrorOf(sphere), "");
  EXPECT_THAT(ErrorOf(Replace(sphere, "position = [0.0, 0.0, 0.0]", "position = [0.0, 0.0, 0.011]")),
              HasSubstr("outside the sphere wall"));
}

TEST(Scene, InconsistentContactPairIsWarnedNotRefused) {
  const Scene s = ParseScene(
      Replace(kTumbler, "collision_time = 1e-4", "collision_time = 1e-4\nstiffness = 7.32e4\ndamping = 0.206"),
      "scene.toml");
  EXPECT_EQ(s.contact.warnings.size(), 2u);
  EXPECT_EQ(s.contact.source, ContactSource::kCollisionTimeRestitution);
  // stiffness + damping alone: t_c and e follow; dt must be below the derived t_c / 5
  const std::string kd = Replace(kTumbler, "collision_time = 1e-4", "stiffness = 2709.06\ndamping = 1392.62");
  const Scene q = ParseScene(kd, "scene.toml");
  EXPECT_EQ(q.contact.source, ContactSource::kStiffnessDamping);
  EXPECT_NEAR(q.contact.particle.collision_time, 1e-4, 1e-9);
  EXPECT_NEAR(q.contact.particle.restitution, 0.87, 1e-6);
}

TEST(Scene, NoLayoutOrBoth) {
  EXPECT_THAT(ErrorOf("[material]\ndensity = 1.0\nrestitution = 0.5\ncollision_time = 1e-4\n"),
              HasSubstr("expected a [tumbler] table or explicit [[particle]] entries"));
  EXPECT_THAT(ErrorOf(std::string(kTumbler) + "[[particle]]\nposition = [0,0,0]\ndiameter = 0.002\n"),
              HasSubstr("not both"));
}

TEST(Scene, MissingFileIsAnInputError) { EXPECT_THROW(LoadScene("/nonexistent/scene.toml"), InputError); }

}  // namespace
}  // namespace tumbler::sim
