#pragma once
// The DEM engine's free functions (MuJoCo habit): validate a Model, make a State, Step.
//
//   Model model;                      // filled by a loader (model.h)
//   ValidateModel(model);             // InputError on a mistake (e.g. dt >= t_c / 5)
//   State state = MakeState(model, x, v, w);   // (n x 3) arrays in particle-id order
//   StepN(model, state, 1000);
//   auto pos = GatherById(state, state.x);     // back in particle-id order
//
// A Model may be swapped between Steps for another one with the same particles (e.g. the
// loader sets omega when rotation starts after settling, or changes gravity): the State stays
// valid. Changing radii, masses or the walls needs a new MakeState.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/sim/model.h"
#include "tumbler/sim/state.h"

namespace tumbler::sim {

// Throws tumbler::InputError with one line naming the field when the model cannot be run:
// sizes of the per-particle arrays, radius <= 0, negative masses, k_n <= 0, gamma_n < 0,
// overdamped contacts, mu < 0, k_s < 0 (or = 0 with mu > 0), dt <= 0, skin <= 0, wall
// parameters, threads < 1, and dt >= t_c / 5 where t_c = pi / sqrt(k_n / m_eff - gamma_n^2) is
// the shortest collision time among the contact kinds present (m_eff from the lightest
// particles), e.g. "model: dt = 3e-05 s is not below t_c / 5 = 2e-05 s (particle-wall t_c =
// 1e-04 s); use a smaller dt".
void ValidateModel(const Model& model);

// Collision time (s) of a contact with these coefficients and reduced mass m_eff, and its
// restitution coefficient: t_c = pi / sqrt(k_n/m_eff - gamma_n^2), e = exp(-gamma_n t_c).
// Returns 0 / 0 when overdamped.
double CollisionTime(const ContactCoefficients& c, double m_eff);
double Restitution(const ContactCoefficients& c, double m_eff);

// A State for `model` at rest in time (step 0, wall_angle 0). x, v, w: (n x 3) in particle-id
// order (v, w may be empty: zero). Fixed particles take x = x_ref, v = omega z^ x x, w = omega
// z^ whatever is passed for them. Builds the neighbour lists and evaluates the forces.
State MakeState(const Model& model, const std::vector<double>& x, const std::vector<double>& v = {},
                const std::vector<double>& w = {});

// After a checkpoint's arrays (ForEachCheckpointArray) and scalars were restored into `state`:
// rebuilds slot_of, the per-slot property copies and the scratch. Throws InputError if the
// arrays do not fit the model.
void RestoreDerived(const Model& model, State& state);

// One velocity-Verlet step of model.dt:
//   v += F dt / 2m, w += T dt / 2I;  x += v dt;  walls turn by omega dt; fixed particles follow;
//   rebuild lists if a particle moved more than skin/2 since the last rebuild;
//   F, T from contacts + gravity at the new x and the half-step v, w;  v += F dt/2m, w += T dt/2I.
void Step(const Model& model, State& state);
void StepN(const Model& model, State& state, std::int64_t steps);

// Forces and torques on every slot for the current x, v, w (what Step uses), into
// state.force / state.torque. Exposed for tests (compare with ReferenceForces).
void ComputeForces(const Model& model, State& state);
// The same forces by a plain O(n^2) loop over all pairs and all walls, with the contact
// histories of the state looked up per pair (no lists, no threads): the reference the
// optimised loop is tested against. force, torque: (n x 3) in slot order.
void ReferenceForces(const Model& model, const State& state, std::vector<double>& force, std::vector<double>& torque);

// Kinetic energy of the moving particles (translation + rotation), J.
double KineticEnergy(const Model& model, const State& state);
// Linear momentum of the moving particles, kg m/s.
Eigen::Vector3d Momentum(const Model& model, const State& state);
// Number of contacts (overlapping pairs + wall contacts) at the current positions.
std::int64_t CountContacts(const Model& model, const State& state);

// A per-slot (n x 3) or (n) array back in particle-id order.
std::vector<double> GatherById(const State& state, const std::vector<double>& per_slot);
// One particle's 3-vector by id.
Eigen::Vector3d ById(const State& state, const std::vector<double>& per_slot, int id);

// Effects the engine switched on for this model, e.g. {"normal: linear spring-dashpot",
// "tangential: Cundall-Strack spring (history)", "walls: sphere (rotating)", "fixed particles: 412"}.
std::vector<std::string> ActiveEffects(const Model& model);

}  // namespace tumbler::sim
