// One side of the in-process A/B of the DEM kernel (see run.sh): the throughput benchmark's
// scene (benchmarks/dem_throughput.cc), built once per source tree under its own namespace
// (-Dmeniscus=mA or mB) and exposed through C functions named by SIDE.
#include "dem/program.h"

using namespace meniscus;
using namespace meniscus::dem;

#define MENISCUS_AB_CAT2(a, b) a##b
#define MENISCUS_AB_CAT(a, b) MENISCUS_AB_CAT2(a, b)

namespace
{
PeriodicCell *warm = nullptr, *current = nullptr;
}

extern "C" void MENISCUS_AB_CAT(setup_, SIDE)(int n, int wet)
{
  PeriodicCell c;
  c.material.normal_stiffness = 1e4;
  c.material.damping_ratio    = law::damping_ratio_from_restitution(0.5);
  PrepareSpec spec;
  spec.n_grains        = n;
  spec.seed            = 2026;
  spec.target_pressure = 1e3;
  spec.friction        = 0.0;
  RelaxCriterion relax;
  relax.ufr_tolerance = 0.05;
  run_preparation(c, spec, 0.7, relax);
  c.material.friction = 0.4;
  c.local_damping     = 0.0;
  if (wet)
    {
      c.material.tangential_law       = TangentialLaw::viscous_coulomb;
      c.material.tangential_viscosity = 0.08;
      c.set_water_content(0.01);
    }
  else
    {
      c.material.tangential_law       = TangentialLaw::cundall_strack;
      c.material.tangential_stiffness = 2.0 / 7.0 * c.material.normal_stiffness;
    }
  c.L.setZero();
  c.L(0, 1)           = 1.0;
  c.compute_stiffness = false;
  c.run(2000);
  warm    = new PeriodicCell(c);
  current = new PeriodicCell(c);
}

extern "C" void MENISCUS_AB_CAT(reset_, SIDE)() { *current = *warm; }
extern "C" void MENISCUS_AB_CAT(run_, SIDE)(int steps) { current->run(steps); }

/// Sum of positions and the shear stress: equal on both sides when the kernels agree bitwise.
extern "C" double MENISCUS_AB_CAT(check_, SIDE)()
{
  double s = 0.0;
  for (const auto &x : current->grains.x)
    s += x.sum();
  return s + current->stress()(0, 1);
}
