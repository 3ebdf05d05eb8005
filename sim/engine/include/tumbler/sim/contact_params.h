#pragma once
// Contact parameters both ways (paper, appendix B).
//
// The normal force of the linear spring-dashpot is F_n = k_n delta - 2 gamma_n m_eff v_n, so the
// overlap obeys m_eff delta'' + 2 gamma_n m_eff delta' + k_n delta = 0: a damped oscillator of
// half period t_c (the collision time) whose rebound speed ratio is e (the restitution):
//   gamma_n = -ln(e) / t_c                       (1/s; appendix B prints ln e / Delta t, sign
//                                                 dropped: gamma_n >= 0 for e <= 1)
//   k_n     = m_eff [ (pi / t_c)^2 + gamma_n^2 ]  (N/m)
// and back: t_c = pi / sqrt(k_n / m_eff - gamma_n^2), e = exp(-gamma_n t_c).
// m_eff = m_i m_j / (m_i + m_j): m/2 for two equal spheres, m for a sphere on a wall (infinite
// mass). The same t_c and e for both contacts give k_n,wall = 2 k_n,pp and the same gamma_n.
//
// Table I of the paper lists k_n = 7.32e4 N/m and gamma_n = 0.206 kg/s; appendix B's formulas
// with d = 2 mm, rho = 1308 kg/m^3, t_c = 1e-4 s, e = 0.87 give k_n ~ 2.7e3 N/m. We derive from
// (t_c, e) and every run says which pair it used (ContactParams::source, Describe()).
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace tumbler::sim {

// What a scene's [material] gave (any subset; DeriveContact decides what is used).
struct ContactInput {
  std::optional<double> collision_time;        // t_c, s
  std::optional<double> restitution;           // e, in (0, 1]
  std::optional<double> stiffness;             // k_n particle-particle, N/m
  std::optional<double> damping;               // gamma_n, 1/s (appendix B's rate, not kg/s)
  std::optional<double> tangential_stiffness;  // k_s particle-particle, N/m (default 2/7 k_n)
  double friction = 0.0;                       // mu (Coulomb), >= 0
  std::optional<double> wall_friction;         // mu of particle-wall contacts (default: friction)
};

// Which pair of inputs fixed the contact.
enum class ContactSource {
  kCollisionTimeRestitution,  // t_c + e -> k_n, gamma_n (the paper's appendix B way)
  kStiffnessDamping,          // k_n + gamma_n -> t_c, e
  kStiffnessRestitution,      // k_n + e -> t_c, gamma_n
};
const char* ToString(ContactSource source);  // "collision_time+restitution", ...

// One contact law's numbers (for particle-particle or particle-wall).
struct ContactLaw {
  double m_eff = 0.0;                 // reduced mass the numbers were derived for, kg
  double stiffness = 0.0;             // k_n, N/m
  double damping = 0.0;               // gamma_n, 1/s (force -2 gamma_n m_eff v_n)
  double tangential_stiffness = 0.0;  // k_s, N/m
  double friction = 0.0;              // mu
  double collision_time = 0.0;        // t_c, s
  double restitution = 0.0;           // e
};

struct ContactParams {
  ContactSource source = ContactSource::kCollisionTimeRestitution;
  double reference_mass = 0.0;  // m of the reference particle (the bed's beads), kg
  ContactLaw particle;          // particle-particle, m_eff = m/2
  ContactLaw wall;              // particle-wall, m_eff = m
  // Inconsistent or ignored inputs, one sentence each (e.g. both stiffness and collision_time).
  std::vector<std::string> warnings;

  // One line, e.g. "contact from collision_time+restitution: t_c = 1e-04 s, e = 0.87 ->
  // particle k_n = 2709 N/m, gamma_n = 1393 1/s, k_s = 774 N/m; wall k_n = 5418 N/m ...".
  std::string Describe() const;
};

struct NormalPair {
  double stiffness = 0.0;  // k_n, N/m
  double damping = 0.0;    // gamma_n, 1/s
};
struct CollisionPair {
  double collision_time = 0.0;  // t_c, s
  double restitution = 0.0;     // e
};

// t_c > 0, 0 < e <= 1, m_eff > 0 (ContactError otherwise).
NormalPair NormalFromCollision(double m_eff, double collision_time, double restitution);
// k_n > 0, gamma_n >= 0 and underdamped (gamma_n^2 < k_n/m_eff), else ContactError.
CollisionPair CollisionFromNormal(double m_eff, double stiffness, double damping);
// k_n + e -> t_c (e in (0, 1]).
double CollisionTimeFromStiffness(double m_eff, double stiffness, double restitution);

// Mass of a sphere, kg.
double SphereMass(double density, double diameter);

// A bad contact input; `key` names the [material] key at fault (for the loader's line number).
class ContactError : public std::invalid_argument {
 public:
  ContactError(std::string key, const std::string& message) : std::invalid_argument(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

// Derives both laws for beads of mass `reference_mass` (kg). Rules:
//  - collision_time + restitution given: used; a stiffness/damping also given that disagrees
//    (relative 1e-6) is ignored with a warning;
//  - else stiffness + damping: t_c, e follow (a restitution also given that disagrees: warning);
//  - else stiffness + restitution: t_c, gamma_n follow;
//  - otherwise ContactError("expected collision_time and restitution, or ...").
// Range errors (e outside (0, 1], t_c <= 0, k_n <= 0, overdamped, ...) throw ContactError
// naming the key ("restitution: expected a number in (0, 1], got 1.3").
ContactParams DeriveContact(const ContactInput& input, double reference_mass);

}  // namespace tumbler::sim
