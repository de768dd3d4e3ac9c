// The DEM issue's throughput scene (described at the head of dem_throughput.cc), shared by that
// benchmark and by the kernel A/B (kernel_ab/side.cc), which compiles it against dem/ of another
// revision under a renamed namespace: it uses only the long-standing PeriodicCell API, and it
// lives inside namespace meniscus so that the two sides' copies stay distinct.
#pragma once

#include <cstddef>

#include "dem/program.h"

namespace meniscus::bench
{
/// N grains jammed without friction at p = 1 kPa, then mu = 0.4 (the layout of the scene).
inline dem::PeriodicCell prepared_scene(std::size_t n)
{
  dem::PeriodicCell c;
  c.material.normal_stiffness = 1e4;
  c.material.damping_ratio    = dem::law::damping_ratio_from_restitution(0.5);
  dem::PrepareSpec spec;
  spec.n_grains        = n;
  spec.seed            = 2026;
  spec.target_pressure = 1e3;
  spec.friction        = 0.0;
  dem::RelaxCriterion relax;
  relax.ufr_tolerance = 0.05;
  dem::run_preparation(c, spec, 0.7, relax);
  c.material.friction = 0.4;
  c.local_damping     = 0.0; // the preparation's numerical damping is not part of the scene
  c.L.setZero();
  return c;
}

/// The scene of one variant, warmed up by 2000 steps of shear (the state every timed run
/// starts from).
inline dem::PeriodicCell warmed_up_scene(dem::PeriodicCell c, bool wet)
{
  if (wet)
    {
      c.material.tangential_law       = dem::TangentialLaw::viscous_coulomb;
      c.material.tangential_viscosity = 0.08;
      dem::check_viscous_time_step(c.material, c.dt, c.grains.min_mass(), c.dt / c.critical_time_step());
      c.set_water_content(0.01);
    }
  else
    {
      c.material.tangential_law       = dem::TangentialLaw::cundall_strack;
      c.material.tangential_stiffness = 2.0 / 7.0 * c.material.normal_stiffness;
    }
  c.L.setZero();
  c.L(0, 1)           = 1.0;
  c.compute_stiffness = false; // strain-driven: no servo needs it
  c.run(2000);
  return c;
}
} // namespace meniscus::bench
