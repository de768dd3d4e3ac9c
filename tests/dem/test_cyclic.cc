// Hard case: 1000 cycles of small cyclic shear of a wet cell. Water is conserved to round-off,
// the neighbour list does not grow, the packing does not heat up.
#include <gtest/gtest.h>

#include <cstdio>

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

// The redistribution rule (WaterRule::redistribute) on a path that makes and breaks contacts:
// every contact carries a bridge, total water is conserved at every step, and each rebuild
// shares it again exactly in proportion to R_i + R_j. The free-water rule on the same path keeps
// fewer bridges (new contacts only get the water of broken bridges).
TEST(WaterRules, RedistributionBridgesEveryContactAndConservesWater)
{
  PeriodicCell rd = loaded_packing(), fw = loaded_packing();
  rd.water.rule = WaterRule::redistribute;
  rd.set_water_content(0.01);
  fw.set_water_content(0.01);
  const double total = rd.water.total;
  ASSERT_GT(total, 0.0);
  const double rate = 0.05 / (4000 * rd.dt); // 5 % shear strain over 4000 steps
  bool overdraft_seen = false;
  for (PeriodicCell *c : {&rd, &fw})
    {
      c->L.setZero();
      c->L(0, 1) = rate;
    }
  for (int chunk = 0; chunk < 40; ++chunk)
    {
      rd.run(100);
      fw.run(100);
      EXPECT_LT(std::abs(rd.water_in_bridges() + rd.water.free - total), 1e-12 * total);
      overdraft_seen |= rd.water.free < 0.0;
      for (const Pair &P : rd.pairs())
        if (P.state & Pair::in_contact)
          {
            ASSERT_TRUE(P.state & Pair::has_bridge) << "a contact without a bridge under redistribution";
          }
    }
  EXPECT_GT(rd.water.formed, 0);
  EXPECT_GT(rd.n_bridges(), fw.n_bridges());

  // A state with an overdraft (negative free water) saves and loads exactly.
  const std::string text = rd.serialize();
  PeriodicCell back;
  back.deserialize(text, "redistribution state");
  EXPECT_EQ(back.serialize(), text);
  EXPECT_EQ(back.water.rule, WaterRule::redistribute);

  rd.rebuild_neighbours();
  EXPECT_EQ(rd.water.free, 0.0);
  double in_bridges = 0.0;
  for (std::size_t p = 0; p < rd.pairs().size(); ++p)
    if (rd.pairs()[p].state & Pair::has_bridge)
      {
        const Pair &P = rd.pairs()[p];
        const double rsum = rd.grains.r[P.i] + rd.grains.r[P.j];
        EXPECT_NEAR(rd.bridges()[p].volume, rd.water.share * rsum, 1e-12 * rd.water.share * rsum);
        in_bridges += rd.bridges()[p].volume;
      }
  EXPECT_NEAR(in_bridges, total, 1e-12 * total);
  std::printf("redistribution: %ld bridges (free-water rule: %ld), formed %ld, overdraft seen %d\n",
              long(rd.n_bridges()), long(fw.n_bridges()), long(rd.water.formed), int(overdraft_seen));
}

// The fixed-share rule on the same path: every contact carries a bridge, every bridge keeps the
// volume q (R_i + R_j) of the wetting's share q bit for bit (no redistribution at rebuilds),
// and the accounting identity bridges + free = V_w holds while the free water turns into the
// overdraft of the bonds formed beyond those the wetting paid for.
TEST(WaterRules, FixedShareKeepsTheWettingVolumesOnEveryNewContact)
{
  PeriodicCell fs = loaded_packing();
  fs.water.rule = WaterRule::fixed_share;
  fs.set_water_content(0.01);
  const double total = fs.water.total, q = fs.water.share;
  ASSERT_GT(q, 0.0);
  fs.L.setZero();
  fs.L(0, 1) = 0.05 / (4000 * fs.dt);
  const std::int64_t rebuilds_before = fs.n_rebuilds();
  for (int chunk = 0; chunk < 40; ++chunk)
    {
      fs.run(100);
      EXPECT_EQ(fs.water.share, q);
      EXPECT_LT(std::abs(fs.water_in_bridges() + fs.water.free - total), 1e-12 * total);
      for (std::size_t p = 0; p < fs.pairs().size(); ++p)
        {
          const Pair &P = fs.pairs()[p];
          if (P.state & Pair::in_contact)
            {
              ASSERT_TRUE(P.state & Pair::has_bridge) << "a contact without a bridge under fixed share";
            }
          if (P.state & Pair::has_bridge)
            {
              ASSERT_EQ(fs.bridges()[p].volume, q * (fs.grains.r[P.i] + fs.grains.r[P.j]));
            }
        }
    }
  EXPECT_GT(fs.n_rebuilds(), rebuilds_before); // the volumes survived rebuilds
  EXPECT_GT(fs.water.formed, fs.water.ruptured); // more bonds than at wetting ...
  EXPECT_LT(fs.water.free, 0.0);                 // ... and their water is an overdraft
  const std::string text = fs.serialize();
  PeriodicCell back;
  back.deserialize(text, "fixed-share state");
  EXPECT_EQ(back.serialize(), text);
  EXPECT_EQ(back.water.rule, WaterRule::fixed_share);
}
