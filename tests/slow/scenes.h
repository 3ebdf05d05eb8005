#pragma once
// The scenes the slow tests share (run once per build through shared_run.h).
namespace tumbler::testing {

// D = 3 cm smooth sphere (D/d = 15: the smallest that keeps a flowing layer over a fixed bed at
// f = 50 %, ~1,000 beads, affordable in CI), f = 50 %, d = 2 mm beads and one d = 3 mm tracer
// (appendix A) started at the wall (tracer_near: near the bottom of the wall at z = 0.6 R, where the pole cameras of
// closed_loop_test.cpp see the wall well; the paper's tracer rides
// there -- started at the bed's centre, a 3 mm tracer in a 4 cm sphere took 3.5 rotations to
// segregate to the wall), 30 rpm, the paper's material (Table I; k_n, gamma_n from t_c = 1e-4 s and
// e = 0.87), dt = t_c / 10 (the one deviation from the paper's t_c / 50, to stay affordable),
// 3 rotations, snapshots every 0.02 s (the wall cameras' 50 frames/s), the passes, residence and
// free-surface observers inline.
inline constexpr const char* kHalfFillTracerName = "tracer50";
inline constexpr const char* kHalfFillTracerScene = R"(seed = 5
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.03
wall = "smooth"
rpm = 30.0
fill = 0.5
[particles]
diameter = 0.002
tracer_diameter = 0.003
tracer_near = [0.0, -0.0105, 0.009]
[fill]
settle_speed = 0.01
settle_max_time = 0.5
[integration]
steps_per_collision = 10
rotations = 3.0
[observe]
passes = true
residence = true
repose = true
[output]
snapshot_interval = 0.02
)";

// The drift scene: bench/drift_crosscheck.sh's (its defaults: seed 3, 2.5 rotations, D = 4 cm,
// f = 30 %, d = 2 mm, 30 rpm, Table I material, dt = t_c / 10, settling capped at 0.6 s), with
// the passes (every T/50), free-surface and mean-field (every 100 steps) observers inline, so
// the LIGGGHTS run of that script is a reference on the same scene.
inline constexpr const char* kDriftName = "drift30";
inline constexpr const char* kDriftScene = R"(gravity = [0.0, -9.81, 0.0]
seed = 3
[material]
density = 1308.0
friction = 0.7
restitution = 0.87
collision_time = 1e-4
[tumbler]
shape = "sphere"
diameter = 0.04
wall = "smooth"
rpm = 30.0
fill = 0.30
[particles]
diameter = 0.002
[fill]
packing_fraction = 0.6
settle_speed = 0.01
settle_max_time = 0.6
[integration]
steps_per_collision = 10
rotations = 2.5
[observe]
passes = true
repose = true
field = { bin = 1.3, every = 100 }
[output]
snapshot_interval = 0.04
)";

}  // namespace tumbler::testing
