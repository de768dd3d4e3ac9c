// Mass scaling of a cell update (HomogenizationSettings::mass_scaling): the true masses, time
// step and dashpots come back bit for bit, and the relaxed answer is the unscaled one's
// equilibrium, reached in fewer steps.
#include <gtest/gtest.h>

#include <cmath>

#include "common.h"
#include "dem/homogenization.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
HomogenizationSettings strict(bool scaled)
{
  HomogenizationSettings s;
  s.inertial_number = 1e-3;
  // Relaxed far below the stress change of the increment, so that both runs end at rest.
  s.relax               = RelaxCriterion{1e-3, 1e-4, 1.0, 200, 200000};
  s.relax_local_damping = 0.2;
  s.mass_scaling        = scaled;
  return s;
}

Mat3 shear(double gamma)
{
  Mat3 H  = Mat3::Zero();
  H(0, 1) = gamma;
  return H;
}
} // namespace

TEST(MassScaling, RestoresMassesTimeStepAndDashpotsExactly)
{
  PeriodicCell c = loaded_packing();
  c.material.friction = 0.4;
  const PeriodicCell before = c;
  apply_increment(c, shear(1e-3), strict(true));
  EXPECT_EQ(c.grains.m, before.grains.m);
  EXPECT_EQ(c.grains.inv_m, before.grains.inv_m);
  EXPECT_EQ(c.grains.inv_inertia, before.grains.inv_inertia);
  EXPECT_EQ(c.dt, before.dt);
  EXPECT_EQ(c.material.density, before.material.density);
  ASSERT_FALSE(c.pairs().empty());
  for (const Pair &P : c.pairs())
    ASSERT_EQ(P.gamma_n, law::normal_damping(c.material.damping_ratio, c.grains.m[P.i], c.grains.m[P.j],
                                             c.material.normal_stiffness));
}

// A cell flattened below its cut-off during the scaled update doubles itself (appending copies
// of its grains): the copies get their originals' true masses back.
TEST(MassScaling, RestoresTheMassesOfACellReplicatedDuringTheUpdate)
{
  const PeriodicCell base = loaded_packing();
  const std::size_t  n    = base.grains.size();
  PeriodicCell       c    = base;
  c.compute_stiffness     = false;
  HomogenizationSettings s;
  s.inertial_number     = 1.0; // fast: this tests the mechanism, not quasi-static answers
  s.max_strain_per_step = 1e-3;
  s.relax.max_steps     = 0;
  s.max_grains          = 64 * n;
  s.mass_scaling        = true;
  apply_increment(c, Vec3(0.75, 0.75, -1.5).asDiagonal(), s); // isochoric, heights 4.5-fold down
  ASSERT_GT(c.grains.size(), n);
  ASSERT_EQ(c.grains.m.size(), c.grains.size());
  for (std::size_t i = 0; i < c.grains.size(); ++i)
    {
      ASSERT_EQ(c.grains.m[i], base.grains.m[i % n]);
      ASSERT_EQ(c.grains.inv_m[i], base.grains.inv_m[i % n]);
      ASSERT_EQ(c.grains.inv_inertia[i], base.grains.inv_inertia[i % n]);
    }
  for (const Pair &P : c.pairs())
    ASSERT_EQ(P.gamma_n, law::normal_damping(c.material.damping_ratio, c.grains.m[P.i], c.grains.m[P.j],
                                             c.material.normal_stiffness));
}

TEST(MassScaling, ReachesTheSameEquilibriumInFewerSteps)
{
  PeriodicCell a = loaded_packing();
  a.material.friction = 0.4;
  PeriodicCell b = a;
  const Mat3   s0 = a.stress();
  const HomogenizedResponse ra = apply_increment(a, shear(2e-4), strict(false));
  const HomogenizedResponse rb = apply_increment(b, shear(2e-4), strict(true));
  ASSERT_TRUE(ra.relaxed && rb.relaxed);
  const double change = (ra.stress - s0).norm(), gap = (rb.stress - ra.stress).norm();
  std::printf("stress change %.4g Pa, scaled - unscaled %.4g Pa; steps %ld scaled, %ld unscaled\n", change, gap,
              long(rb.steps), long(ra.steps));
  EXPECT_GT(change, 0.0);
  // Measured: 0.23 % of the change (the sliding contacts take other paths to rest).
  EXPECT_LT(gap, 0.02 * change);
  EXPECT_LT(rb.steps, ra.steps);
}
