#pragma once
// The DEM engine's constant MODEL (MuJoCo habit): everything that does not change while the
// engine steps -- the particles' static properties, the contact coefficients, the walls, the
// rotation, gravity, dt. Plain data; the engine never parses files. A loader (scene_*.cpp)
// fills a Model, calls ValidateModel (step.h), builds a State (MakeState) and calls Step.
//
// Physics (paper, appendix B; identical to the peers' LIGGGHTS deck
// `hooke/stiffness tangential history tangential_damping off`, see bench/peers/):
//   normal      F_n = k_n delta - 2 gamma_n m_eff v_n      (along n, repulsive > 0; no clamp)
//               m_eff = m_i m_j / (m_i + m_j); against a wall or a fixed (rough-wall) particle
//               m_eff = m of the moving particle (the wall has infinite mass)
//   tangential  Cundall-Strack spring: zeta += v_t dt (kept in the tangent plane as the contact
//               rotates, |zeta| preserved), F_t = -k_s zeta, capped at mu |F_n| (sliding: zeta
//               rescaled to the cap), no tangential dashpot. With mu = 0 no history exists.
//               Alternative (tangential_law = kSlipDirection): appendix B's formula read
//               literally, F_t = -min(mu |F_n|, k_s |zeta|) v_t / |v_t| (see contact_laws.h).
//   integrator  velocity Verlet for x, v and omega (solid spheres, I = 2/5 m r^2).
//
// Coordinates as in the paper: tumbler axis z through the origin, gravity along -y.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace tumbler::sim {

// Coefficients of one contact kind. gamma_n is appendix B's rate with the sign that makes it
// positive: gamma_n = -ln(e) / t_c (1/s); the damping force is -2 gamma_n m_eff v_n.
struct ContactCoefficients {
  double k_n = 0.0;      // normal stiffness, N/m
  double gamma_n = 0.0;  // normal damping rate, 1/s (>= 0)
  double k_s = 0.0;      // tangential stiffness, N/m (the paper's deck: 2/7 k_n)
  double mu = 0.0;       // Coulomb friction coefficient (0: no tangential force, no history)
};

// The tangential force law (contact_laws.h). kCundallStrack is the peers' (LIGGGHTS `tangential
// history`, LAMMPS `tangential linear_history`); kSlipDirection is appendix B's formula as printed.
enum class TangentialLaw {
  kCundallStrack,  // F_t = -k_s zeta, capped at mu |F_n| (zeta rescaled to the cap)
  kSlipDirection,  // F_t = -min(mu |F_n|, k_s |zeta|) sign(v_t); zeta = integral of v_t, uncapped
};
const char* ToString(TangentialLaw law);  // "cundall-strack" | "slip-direction"

// Analytic walls. Curved walls are closed tumbler shapes centred at the origin with axis z;
// they hold the particles INSIDE. A plane holds particles on the side its normal points to.
enum class WallGeometry {
  kPlane,       // point, normal
  kSphere,      // radius (inside)
  kCylinder,    // radius, flat endwalls at z = +-half_width
  kDoubleCone,  // truncated double cone: radius r(z) = radius - (radius - pole_radius) |z| /
                // half_width for |z| <= half_width, flat endwalls (discs of pole_radius) at
                // z = +-half_width
};
const char* ToString(WallGeometry geometry);  // "plane" | "sphere" | "cylinder" | "double-cone"

struct Wall {
  WallGeometry geometry = WallGeometry::kPlane;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // plane: a point on it, m
  Eigen::Vector3d normal{0.0, 1.0, 0.0};            // plane: unit normal toward the particles
  double radius = 0.0;                              // sphere radius / cylinder radius / double-cone equator radius, m
  double pole_radius = 0.0;                         // double cone: radius at the endwalls, m
  double half_width = 0.0;                          // cylinder, double cone: endwalls at z = +-half_width, m
  // Whether the wall turns with the tumbler: its surface velocity omega z^ x r enters each
  // contact (the shape itself stays put). Plane walls may rotate too (velocity omega z^ x r).
  bool rotates = true;
};

// Execution settings (do not change the physics, nor a single bit of the results: the force
// sums follow the force blocks, not the threads, so any thread count gives the same bits;
// tests/sim/pair_loop_test.cpp AnyThreadCountGivesTheSameBits).
struct ExecutionOptions {
  int threads = 1;     // OpenMP threads for the pair, wall and integration loops
  int sort_every = 1;  // re-sort particles by grid cell every k-th neighbour rebuild (0: never)
  bool avx2 = true;    // evaluate the contact laws four contacts at a time where the processor
                       // has AVX2 (false: two at a time, SSE2); both give the same bits
};

struct Model {
  // ---- particles: index = particle id (the order the loader gave them) -------------------
  int n = 0;                          // number of particles (moving + fixed)
  std::vector<double> radius;         // (n), m
  std::vector<double> inv_mass;       // (n), 1/kg; 0 for fixed particles
  std::vector<double> inv_inertia;    // (n), 1/(kg m^2); 1 / (2/5 m r^2); 0 for fixed particles
  std::vector<std::int32_t> species;  // (n), index (0 = dark bead, 1 = light/band, 2 = tracer, ...)
  std::vector<std::uint8_t> fixed;    // (n), 1 = rough-wall particle: moves rigidly about z,
                                      //      x = R_z(wall_angle) x_ref, v = omega z^ x x,
                                      //      angular velocity omega z^; never integrated
  std::vector<double> x_ref;          // (n x 3), m: position of fixed particles at wall_angle = 0
                                      //      (ignored for moving particles; may stay empty if
                                      //      no particle is fixed)

  // ---- contacts ------------------------------------------------------------------------
  ContactCoefficients particle_particle;  // between two moving particles
  ContactCoefficients particle_wall;      // moving particle vs analytic wall or fixed particle
  // Warning threshold: a contact whose overlap exceeds this fraction of the smaller diameter is
  // counted in State::warnings.overlap.
  double overlap_warn_fraction = 0.05;

  // ---- walls, rotation, gravity, time ----------------------------------------------------
  std::vector<Wall> walls;
  // The closed wall (index into walls) that defines "inside the tumbler" for the warning
  // "particle outside the tumbler"; -1: none (explicit scenes with planes only).
  int container = -1;
  double omega = 0.0;                        // rotation rate about +z, rad/s
  Eigen::Vector3d gravity{0.0, -9.81, 0.0};  // m/s^2
  double dt = 0.0;                           // time step, s
  double skin = 0.0;                         // neighbour-list skin, m (e.g. 0.2 d)
  ExecutionOptions execution;
  TangentialLaw tangential_law = TangentialLaw::kCundallStrack;  // used when HasFriction()

  // Helpers.
  double Mass(int i) const { return inv_mass[i] > 0.0 ? 1.0 / inv_mass[i] : 0.0; }  // kg (0: fixed)
  int NumMoving() const;                                                            // particles with fixed == 0
  bool HasFriction() const { return particle_particle.mu > 0.0 || particle_wall.mu > 0.0; }
};

// Adds one moving solid sphere (diameter d, density rho) to the model and returns its id:
// radius d/2, m = rho pi d^3 / 6, I = 2/5 m r^2.
int AddSphere(Model& model, double diameter, double density, std::int32_t species = 0);
// Adds one fixed (rough-wall) particle at x_ref (its position at wall_angle = 0), returns its id.
int AddFixedSphere(Model& model, double diameter, const Eigen::Vector3d& x_ref, std::int32_t species = -1);

}  // namespace tumbler::sim
