// The seed campaign's grains, laws and box, shared by the campaign (campaign.cc) and the
// shear-box throughput benchmark (shear_box_throughput.cc), so that the benchmark times the
// scene the campaign runs. The choices are explained in benchmarks/seed_table1/README.md.
#pragma once

#include <cmath>

#include "dem/pair_laws.h"
#include "dem/shear_box.h"

namespace meniscus::bench
{
constexpr double seed_rho_s = 2600.0; ///< glass [kg/m^3]

/// Glass beads and water, set once for every run: k_n = 400 N/m, e = 0.5, mu = 0.3,
/// Cundall-Strack spring k_t = 2/7 k_n, gamma = 0.073 N/m, theta = 0.
inline dem::Material seed_grain_material()
{
  dem::Material m;
  m.density              = seed_rho_s;
  m.normal_stiffness     = 400.0;
  m.damping_ratio        = dem::law::damping_ratio_from_restitution(0.5);
  m.friction             = 0.3;
  m.tangential_law       = dem::TangentialLaw::cundall_strack;
  m.tangential_stiffness = 2.0 / 7.0 * m.normal_stiffness;
  m.surface_tension      = 0.073;
  m.contact_angle        = 0.0;
  return m;
}

/// Shear velocity [m/s] giving the inertial number I with the shear rate V / (2 h_zone) at
/// sigma [Pa], for grains of mean diameter d_mean [m].
inline double seed_velocity_for(double inertial, double sigma, double h_zone, double d_mean)
{
  return inertial * 2.0 * h_zone / (d_mean * std::sqrt(seed_rho_s / sigma));
}

/// The campaign's box test: the paper's 7307 grains (diameters uniform in [0.8, 2.5] mm) in
/// 40 x 40 mm, or a quick one with the same grains and box shape (1500 grains, 23.4 x 23.4 mm);
/// travel 8 mm (2.5 quick), residual window from 0.625 of it (0.5 quick).
inline dem::ShearTestSpec seed_box_spec(bool quick)
{
  dem::ShearTestSpec s;
  s.material      = seed_grain_material();
  s.wall_friction = 0.3;
  s.sizes.d_min   = 0.8e-3;
  s.sizes.d_max   = 2.5e-3;
  s.n_grains      = quick ? 1500 : 7307;
  s.length = s.width = quick ? 0.0234 : 0.04;
  s.preparation_friction = 0.3;
  s.preparation_stress   = 100.0;
  s.travel        = quick ? 0.0025 : 0.008;
  s.residual_from = quick ? 0.5 : 0.625;
  s.zone_half_thickness = 0.004; // ~5 <D> each side: the band of Fig. 4-type boxes
  s.time_step_factor = 0.3;
  s.max_relax_steps  = 10000;
  return s;
}
} // namespace meniscus::bench
