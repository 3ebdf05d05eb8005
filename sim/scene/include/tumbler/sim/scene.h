#pragma once
// A scene: what to simulate and what to observe (docs/scenes.md), as typed, validated
// values. The TOML is parsed once, at the edge, by LoadScene (scene_loader.h); nothing below
// the loader sees text. Two layouts:
//  - explicit (validation) scenes: [[particle]] entries and [[wall]] entries (plane, sphere,
//    cylinder, double cone), a duration;
//  - tumbler scenes: [tumbler], [particles], optional [fill], a duration or a number of
//    rotations after filling and settling.
// SI units everywhere. Coordinates as in the paper: rotation axis z, gravity along -y.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/core/geometry.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/contact_params.h"
#include "tumbler/sim/model.h"
#include "tumbler/sim/observe_options.h"

namespace tumbler::sim {

struct MaterialSpec {
  double density = 0.0;  // rho, kg/m^3
  ContactInput contact;  // as given; `contact_params` below is what the run uses
  // [material] tangential_law = "cundall-strack" (default, the peers') | "slip-direction"
  // (appendix B's formula as printed; model.h, contact_laws.h).
  TangentialLaw tangential_law = TangentialLaw::kCundallStrack;
};

// An explicit particle ([[particle]]).
struct ParticleSpec {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();          // m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s
  double diameter = 0.0;                                       // m
  std::int32_t species = 0;                                    // index (0 = dark bead)
  int line = 0;                                                // where it was given
};

enum class WallKind { kPlane, kSphere, kCylinder, kDoubleCone };
const char* ToString(WallKind kind);  // "plane" | "sphere" | "cylinder" | "double-cone"

// An explicit wall ([[wall]]). Curved walls hold the particles inside, their axis is z
// through `center`, and they may rotate about that axis.
struct WallSpec {
  WallKind kind = WallKind::kPlane;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // plane: a point on it, m
  Eigen::Vector3d normal{0.0, 1.0, 0.0};             // plane: unit normal toward the particles
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // curved walls: centre, m
  TumblerGeometry geometry;                          // curved walls: the shape (geometry.h)
  double rpm = 0.0;                                  // rotation about the z axis, rev/min
  int line = 0;
};

enum class WallSurface { kSmooth, kRough };  // rough: a monolayer of fixed wall particles
const char* ToString(WallSurface surface);   // "smooth" | "rough"

struct TumblerSpec {
  TumblerGeometry geometry;  // sphere / double cone / cylinder (core geometry), centred at origin
  WallSurface wall = WallSurface::kSmooth;
  std::optional<double> wall_bead_diameter;  // rough wall: its fixed beads' diameter, m (absent: d)
  double rpm = 0.0;                          // rotation rate about +z, rev/min
  double fill = 0.0;                         // f: fraction of the tumbler volume occupied by the bed, (0, 1)
  double omega() const;                      // rad/s
};

inline constexpr int kMaxTracers = 8;  // tracer beads a scene may ask for ([particles] tracers)

struct BedSpec {                           // [particles]
  double diameter = 0.0;                   // d, m
  std::optional<double> band_z1, band_z2;  // band: beads with z1 < z < z2 at rotation start, m
  std::optional<double> tracer_diameter;   // tracer beads of this diameter, m
  int tracers = 0;                         // number of tracer beads, 0..8 (with tracer_diameter: >= 1)
  // Where a single tracer starts: the free site of the initial lattice nearest this point (m);
  // absent: the middle of the bed (e.g. [0, -R, 0.3 R]: at the wall, as the paper's 3 mm tracer
  // rides after it has segregated there).
  std::optional<Eigen::Vector3d> tracer_near;
  bool has_band() const { return band_z1.has_value(); }
};

struct FillSpec {                 // [fill]
  double packing_fraction = 0.6;  // phi of the settled bed: N = f phi V / V_particle
  double settle_speed = 0.005;    // settled when KE/particle < m v^2/2 with this v, m/s
  double settle_max_time = 2.0;   // cap on the settling time, s
  // match_level: after settling, measure where the free surface stands (fill.h MeasureBedLevel)
  // and, when the fill under it is more than fill_tolerance from the requested fill, refill
  // with the bead count scaled by the volume ratio and settle again (at most max_settles
  // settles). Off: N from packing_fraction alone (the achieved fill is still measured,
  // recorded and warned about).
  bool match_level = false;
  double fill_tolerance = 0.01;  // |achieved - requested| fill fraction (bed-to-bed spread of a
                                 // D = 4 cm bed: ~0.007)
  int max_settles = 3;
};

struct IntegrationSpec {
  double dt = 0.0;                            // s (given, or t_c / steps_per_collision)
  std::optional<double> steps_per_collision;  // as given
  std::optional<double> duration;             // s (after settling for tumbler scenes)
  std::optional<double> rotations;            // tumbler scenes: rotations after settling
};

struct FieldObserveSpec {
  double bin = 1.3;  // bin width in particle diameters
  int every = 100;   // sampling interval, steps
};
struct ObserveSpec {  // [observe]: each entry switches an observer on
  bool passes = false;
  PassesOptions passes_options;        // passes = { ... } (observe_options.h)
  bool residence = false;              // the tracer's tau/T, tau_fl/T (needs a tracer)
  ResidenceOptions residence_options;  // residence = { ... }
  bool repose = false;                 // free surface: dynamic angle of repose vs time
  std::optional<FieldObserveSpec> field;
  std::vector<double> band_rotations;  // rotations at which the band is measured
  std::vector<double> sections;        // x offsets of yz cut planes, m
  bool any() const { return passes || residence || repose || field || !band_rotations.empty() || !sections.empty(); }
};

struct OutputSpec {
  std::optional<double> snapshot_interval;    // s; absent: only the final snapshot
  std::optional<double> checkpoint_interval;  // s; absent: no checkpoints (no --resume)
};

struct Scene {
  std::string source_name;                   // file name (as given)
  std::string source_text;                   // the TOML text, verbatim (goes to /meta)
  Eigen::Vector3d gravity{0.0, -9.81, 0.0};  // m/s^2
  std::uint64_t seed = 1;                    // RNG seed (filling)
  MaterialSpec material;
  ContactParams contact;            // derived (contact_params.h), for the reference bead
  double reference_diameter = 0.0;  // the bead the contact was derived for, m
  IntegrationSpec integration;
  OutputSpec output;
  ObserveSpec observe;

  // Exactly one of these two layouts:
  std::optional<TumblerSpec> tumbler;   // tumbler scene
  BedSpec bed;                          // tumbler scene only
  FillSpec fill;                        // tumbler scene only
  std::vector<ParticleSpec> particles;  // explicit scene
  std::vector<WallSpec> walls;          // explicit scene

  bool is_tumbler() const { return tumbler.has_value(); }
  // Rotation phase length, s: duration, or rotations / (rpm / 60).
  double run_time() const;
  // The /meta tumbler.* keys of a tumbler scene (shape, fill, rpm, bead diameter, band).
  TumblerKeys keys() const;
};

}  // namespace tumbler::sim
