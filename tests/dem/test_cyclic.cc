// Hard case: 1000 cycles of small cyclic shear of a wet cell. Water is conserved to round-off,
// the neighbour list does not grow, the packing does not heat up.
#include <gtest/gtest.h>

#include "common.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

TEST(CyclicShear, ThousandCyclesConserveWaterAndList)
{
  PeriodicCell c = loaded_packing();
  c.set_water_content(0.01);
  c.compute_stiffness = false;
  const double total = c.water.total;
  const std::size_t pairs0 = c.pairs().size();
  const double amplitude = 2e-4;
  const int    steps_per_leg = 50; // 4 legs a cycle: 0 -> +a -> 0 -> -a -> 0
  const double rate = amplitude / (steps_per_leg * c.dt);
  double max_water_error = 0.0, max_kinetic = 0.0;
  for (int cycle = 0; cycle < 1000; ++cycle)
    for (int leg = 0; leg < 4; ++leg)
      {
        c.L.setZero();
        c.L(0, 1) = (leg == 0 || leg == 3) ? rate : -rate;
        c.run(steps_per_leg);
        max_water_error = std::max(max_water_error, std::abs(c.water_in_bridges() + c.water.free - total));
        if (cycle > 10)
          max_kinetic = std::max(max_kinetic, c.kinetic_energy());
      }
  EXPECT_LT(max_water_error, 1e-12 * total);
  EXPECT_LT(c.pairs().size(), 1.2 * pairs0); // the list tracks neighbours, it does not accumulate
  // Kinetic energy stays far below the elastic energy stored in the contacts (no heating).
  EXPECT_LT(max_kinetic, 0.1 * c.elastic_energy());
  EXPECT_TRUE(std::isfinite(c.stress().norm()));
  EXPECT_NEAR(c.strain(0, 1), 0.0, 1e-12); // the path closed
}

TEST(HardCases, TimeStepAboveStableLimitIsRefusedOrCaught)
{
  PeriodicCell c = loaded_packing();
  EXPECT_THROW(c.set_time_step_factor(0.8), InputError); // refused unless forced
  c.set_time_step_factor(2.5, /*force=*/true);           // beyond leapfrog's 2 sqrt(m/k)
  Program prog;
  prog.progress = false;
  prog.output_interval = 100;
  Stage s;
  s.kind = StageKind::load;
  s.control.L(0, 1) = 1.0;
  s.strain_amount = 1.0;
  prog.stages.push_back(s);
  // The run must stop with a RunError (non-finite stress) rather than write garbage on.
  EXPECT_THROW(ProgramRunner(c, prog).run(), RunError);
}
