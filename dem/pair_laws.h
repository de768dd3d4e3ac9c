// Pair laws of the DEM engine: small pure functions of a pair's parameters, its kinematics
// and (for history-dependent laws) its own state. No containers, no I/O, no units to convert:
// everything is SI. A two-sphere test can call them without a scene.
//
// Sign conventions used throughout dem/:
//   gap       delta_n = |x_j - x_i| - R_i - R_j   (negative in contact)
//   v_n       d(delta_n)/dt                        (positive when separating)
//   f_n       normal force magnitude, positive = repulsive
//   f_c       capillary force, negative = attractive (paper's convention)
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "dem/types.h"

namespace meniscus::dem::law
{

constexpr double pi = 3.14159265358979323846;

/// Damping ratio of a linear spring-dashpot that gives restitution coefficient e:
/// zeta = -ln(e) / sqrt(pi^2 + ln(e)^2). Exact for the linear law (eq. 1 of the seed paper);
/// see e.g. Schwager & Poeschel, Granular Matter 9 (2007). e must lie in (0, 1].
inline double damping_ratio_from_restitution(double e)
{
  const double le = std::log(e);
  return -le / std::sqrt(pi * pi + le * le);
}

/// Largest time step [s] at which the viscous branch of eq. 2 (f_t = -gamma_t v_s below the
/// Coulomb cap), integrated explicitly, stays stable in a packing: dt_max = m_min / (14 gamma_t).
/// Why: one step of f_t changes the sliding velocity of a contact between grains i, j by
/// -gamma_t v_s dt (1/m_i + 1/m_j)(1 + m R^2 / I), and m R^2 / I = 5/2 for spheres, so for the
/// two lightest grains the factor is S = 7 gamma_t dt / m_min. One contact alone is stable
/// below S = 2; a light grain held by several contacts, whose rotation couples them, loses
/// stability earlier. Measured at rest in jammed packings of 150 and 400 grains (1 kPa,
/// k_n = 1e4 N/m, mu = 0.4; benchmarks/run.sh viscous_limit): no contact at the Coulomb cap up
/// to S = 1; S = 1.2: 0.5-0.6 % of them at the cap and an unbalanced force ratio of 0.009-0.012;
/// S = 1.5: 6 %, 0.06-0.08; S = 3: 56-58 %, 0.34-0.39. With Cundall local damping 0.7 left on
/// (the hard-case test's packing) the onset comes earlier: 11 % at S = 1, 40 % at S = 1.5.
/// Beyond the onset the contacts chatter at the cap, the sliding velocity changing sign every
/// step. The limit, S = 0.5, keeps a margin of 1.5 below the earliest onset seen. Infinite for
/// gamma_t = 0.
inline double viscous_friction_time_step_limit(double gamma_t, double m_min)
{
  return gamma_t > 0.0 ? m_min / (14.0 * gamma_t) : std::numeric_limits<double>::infinity();
}

/// gamma_n = 2 zeta sqrt(m_eff k_n), m_eff = m1 m2 / (m1 + m2). [N s/m]
inline double normal_damping(double zeta, double m1, double m2, double k_n)
{
  return 2.0 * zeta * std::sqrt(m1 * m2 / (m1 + m2) * k_n);
}

/// Duration of a binary collision of the linear spring-dashpot:
/// t_c = pi / sqrt(k_n/m_eff - (gamma_n / (2 m_eff))^2).
inline double collision_time(double k_n, double gamma_n, double m_eff)
{
  const double w0sq = k_n / m_eff;
  const double b    = gamma_n / (2.0 * m_eff);
  return pi / std::sqrt(w0sq - b * b);
}

/// Normal contact force, seed paper eq. 1: f_n = -k_n delta_n - gamma_n v_n for delta_n <= 0,
/// written with f_n positive when repulsive and v_n = d(delta_n)/dt, so that the dashpot opposes
/// approach and separation alike. The force is clamped at zero: a dashpot must not pull grains
/// together while they separate (cohesion is the capillary law's job alone).
inline double normal_spring_dashpot(double k_n, double gamma_n, double gap, double v_n)
{
  return std::max(0.0, -k_n * gap - gamma_n * v_n);
}

/// Three Cartesian components as plain scalars, for the batched pair kernels: GCC vectorises a
/// loop over pairs only when no per-pair array (Vec3's storage is one) lives in its body.
struct Xyz
{
  double x, y, z;
};

inline Xyz  to_xyz(const Vec3 &v) { return {v[0], v[1], v[2]}; }
inline Vec3 to_vec3(const Xyz &v) { return {v.x, v.y, v.z}; }

/// Viscous-regularised Coulomb friction, seed paper eq. 2:
///   f_t = -min(gamma_t |v_s|, mu f_n) v_s / |v_s|
/// (opposing the sliding velocity v_s at the contact point). No spring, hence no memory.
/// Returns the force on grain j when v_s is j's velocity relative to i. No branches: the
/// batched pair loop vectorises with it.
inline Xyz viscous_coulomb(double gamma_t, double mu, double f_n, const Xyz &v_s)
{
  const double speed     = std::sqrt(v_s.x * v_s.x + v_s.y * v_s.y + v_s.z * v_s.z);
  const double magnitude = std::min(gamma_t * speed, mu * f_n);
  const double factor    = speed > 0.0 ? -magnitude / speed : 0.0;
  return {factor * v_s.x, factor * v_s.y, factor * v_s.z};
}

inline Vec3 viscous_coulomb(double gamma_t, double mu, double f_n, const Vec3 &v_s)
{
  return to_vec3(viscous_coulomb(gamma_t, mu, f_n, to_xyz(v_s)));
}

/// Cundall & Strack (Geotechnique 29, 1979) incremental tangential spring with a Coulomb cap.
/// The elastic displacement u_t is first carried with the contact: projected on the current
/// tangent plane (the plane turns with the pair; the length lost is second order in the
/// rotation per step, and the caller rotates u_t with the cell spin), then
///   u_t += v_s dt,   f_t = -k_t u_t,   |f_t| <= mu f_n  (u_t shortened on the cap).
/// Returns true when the contact slides. u_t is the pair's history. The cap is a select, not a
/// branch (batched pair loops vectorise with it); a cap of zero clears the spring.
inline bool cundall_strack(double k_t, double mu, double f_n, const Xyz &n, const Xyz &v_s, double dt,
                           Xyz &u_t, Xyz &f_t)
{
  const double un = n.x * u_t.x + n.y * u_t.y + n.z * u_t.z;
  u_t.x = u_t.x - un * n.x + dt * v_s.x;
  u_t.y = u_t.y - un * n.y + dt * v_s.y;
  u_t.z = u_t.z - un * n.z + dt * v_s.z;
  const double f2    = k_t * k_t * (u_t.x * u_t.x + u_t.y * u_t.y + u_t.z * u_t.z);
  const double f_max = mu * f_n;
  const bool   slide = f2 > f_max * f_max;
  // On the cone exactly: shorten the spring so that |f_t| = mu f_n.
  const double scale = slide ? f_max / std::sqrt(f2) : 1.0;
  u_t = {scale * u_t.x, scale * u_t.y, scale * u_t.z};
  f_t = {-k_t * u_t.x, -k_t * u_t.y, -k_t * u_t.z};
  return slide;
}

inline bool cundall_strack(double k_t, double mu, double f_n, const Vec3 &n, const Vec3 &v_s,
                           double dt, Vec3 &u_t, Vec3 &f_t)
{
  Xyz u = to_xyz(u_t), f;
  const bool slide = cundall_strack(k_t, mu, f_n, to_xyz(n), to_xyz(v_s), dt, u, f);
  u_t = to_vec3(u);
  f_t = to_vec3(f);
  return slide;
}

/// Coefficients of the Soulie et al. (Int. J. Numer. Anal. Meth. Geomech. 30, 2006) capillary
/// bridge law, seed paper eq. 3, for a bridge of volume V_b between radii R1 <= R2, contact angle
/// theta [rad] and surface tension gamma [N/m]:
///   v = V_b / R2^3,  A = -1.1 v^-0.53,
///   B = (-0.148 ln v - 0.96) theta^2 - 0.0082 ln v + 0.48,   C = 0.0018 ln v + 0.078,
///   f_c = -pi gamma sqrt(R1 R2) (exp(A delta_n / R2 + B) + C)   for delta_n > 0,
///   held at its delta_n = 0 value in contact.
/// Rupture (seed paper eq. 4, Lian et al., J. Colloid Interface Sci. 161, 1993):
///   delta_0 = (1 + theta/2) V_b^(1/3).
/// The pre-computed form below makes the per-step cost one exp().
struct CapillaryBridge
{
  double prefactor;        ///< pi gamma sqrt(R1 R2)              [N]
  double a_over_r2;        ///< A / R2                             [1/m]
  double exp_b;            ///< exp(B)                             [-]
  double c;                ///< C                                  [-]
  double rupture_distance; ///< delta_0                            [m]
};

inline CapillaryBridge soulie_bridge(double r_a, double r_b, double volume, double gamma,
                                     double theta)
{
  const double r1 = std::min(r_a, r_b);
  const double r2 = std::max(r_a, r_b);
  const double v  = volume / (r2 * r2 * r2);
  const double lv = std::log(v);
  CapillaryBridge b;
  b.prefactor        = pi * gamma * std::sqrt(r1 * r2);
  b.a_over_r2        = -1.1 * std::pow(v, -0.53) / r2;
  b.exp_b            = std::exp((-0.148 * lv - 0.96) * theta * theta - 0.0082 * lv + 0.48);
  b.c                = 0.0018 * lv + 0.078;
  b.rupture_distance = (1.0 + 0.5 * theta) * std::cbrt(volume);
  return b;
}

/// Capillary force of an intact bridge at gap delta_n [N], negative (attractive).
inline double capillary_force(const CapillaryBridge &b, double gap)
{
  // In contact the force is held at its gap-0 value; exp(0) = 1 exactly, so skipping the call
  // there (most bridges of a packing are in contact) changes no result.
  const double e = gap > 0.0 ? std::exp(b.a_over_r2 * gap) : 1.0;
  return -b.prefactor * (b.exp_b * e + b.c);
}

/// Force scale kappa of eq. 5, f_max = kappa sqrt(D1 D2): kappa = (pi/2) gamma (exp(B) + C).
inline double capillary_kappa(const CapillaryBridge &b, double r_a, double r_b)
{
  // prefactor = pi gamma sqrt(R1 R2) = (pi/2) gamma sqrt(D1 D2)
  return b.prefactor * (b.exp_b + b.c) / (2.0 * std::sqrt(r_a * r_b));
}

} // namespace meniscus::dem::law
