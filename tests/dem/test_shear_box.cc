// The wall-bounded direct shear box: wall contacts against closed forms, then a reduced
// campaign (2 water contents x 2 normal stresses) checking what must hold at any size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "benchmarks/seed_table1/box_scene.h"
#include "dem/shear_box.h"

using namespace meniscus::dem;

namespace
{
/// One grain of radius r above the bottom wall of a wide box, plate far above.
ShearBox one_grain(double r, double gap)
{
  ShearBox b;
  b.length = b.width = 0.02;
  b.split   = 0.01;
  b.plate_z = 0.05;
  b.plate_fixed = true;
  b.material.tangential_law = TangentialLaw::cundall_strack;
  b.material.tangential_stiffness = 2.0 / 7.0 * b.material.normal_stiffness;
  b.grains.add(Vec3(0.01, 0.01, r + gap), r, b.material.density);
  b.set_time_step_factor(0.05);
  b.initialize();
  return b;
}

/// n grains of the seed campaign (diameters uniform in [0.8, 2.5] mm, its grain parameters:
/// benchmarks/seed_table1/README.md) in a square box of side `side` [m].
ShearTestSpec campaign_grains(std::size_t n, double side)
{
  ShearTestSpec s;
  s.material = meniscus::bench::seed_grain_material();
  s.n_grains = n;
  s.length = s.width = side;
  s.sizes.d_min = 0.8e-3;
  s.sizes.d_max = 2.5e-3;
  return s;
}
} // namespace

// A grain at rest on the bottom wall carries its weight: the wall force is m g and the overlap
// m g / k_n. Damping makes the final state static; tolerance 1e-6 relative is far above the
// round-off of 2e4 steps and far below any wrong sign or factor.
TEST(ShearBoxWall, GrainOnBottomCarriesItsWeight)
{
  const double r = 1e-3;
  ShearBox b = one_grain(r, 0.0);
  b.run(20000);
  const double mg = b.grains.m[0] * 9.81;
  EXPECT_NEAR(b.wall_forces()[0].z(), -mg, 1e-6 * mg); // force of the grain on the wall: down
  EXPECT_NEAR(b.grains.x[0].z() - r, -mg / b.material.normal_stiffness, 1e-6 * mg / b.material.normal_stiffness);
  EXPECT_LT(b.grains.v[0].norm(), 1e-9);
}

// The wall is an infinite-mass partner: a grain sliding at constant velocity along the
// bottom under gravity with Coulomb friction decelerates at mu g (its spin picks up part of
// the impulse: for a sphere, translation stops when v = 5/7 v0 rolls without slip).
TEST(ShearBoxWall, SlidingGrainReachesRollingAtFiveSevenths)
{
  const double r = 1e-3;
  ShearBox b = one_grain(r, 0.0);
  b.run(20000); // settle
  b.grains.v[0] = Vec3(0.05, 0, 0);
  b.wall_friction = 0.3;
  b.run(40000);
  // Rolling without slip: v = omega r. 2 % covers the tangential-spring elasticity.
  EXPECT_NEAR(b.grains.v[0].x(), 5.0 / 7.0 * 0.05, 0.02 * 0.05);
  EXPECT_NEAR(b.grains.w[0].y() * r, b.grains.v[0].x(), 0.02 * 0.05);
}

// A wall bridge: the Soulie law (eq. 3) with both radii equal to the grain radius (the wall
// is the grain's mirror image, documented in shear_box.h), at the gap between grain surface
// and wall. Checked at a distance, where nothing else acts, against the closed form.
TEST(ShearBoxWall, WallBridgeGivesSoulieForceWithMirrorRadius)
{
  const double r = 1e-3;
  ShearBox b = one_grain(r, 0.0);
  b.gravity = Vec3::Zero();
  b.wall_bridges = true;
  b.grains.x[0].z() = r - 1e-7; // touching
  b.initialize();
  b.set_water_content(0.01);
  const double v_b = 0.01 * b.material.density * b.solid_volume() / b.material.water_density;
  const double gap = 2e-5;
  b.grains.x[0].z() = r + gap;
  b.grains.v[0].setZero();
  b.run(1);
  const auto law = law::soulie_bridge(r, r, v_b, 0.073, 0.0);
  const double expected = law::capillary_force(law, gap);
  EXPECT_EQ(b.n_wall_bridges(), 1);
  // The whole water goes to the only contact; the force on the wall is -f_c (pulled up).
  EXPECT_NEAR(b.wall_forces()[0].z(), -expected, 1e-9 * std::abs(expected));
  EXPECT_LT(expected, 0.0);
}

// Reduced campaign: a few hundred grains, 2 water contents x 2 normal stresses, on six
// samples deposited with different seeds (each tau below is the mean over the six). One
// 600-grain box is too small to pass or fail on its own: its residual tau moves by 20-70 Pa
// with the round-off of the force sums (a summation order changed by a renumbering gave wet
// cohesions of 1, 99 and 159 Pa and dry slopes of 0.43-0.62 on one sample), and a two-point
// fit doubles that in c.
TEST(ShearBoxCampaign, CohesionAndFrictionOfAReducedCampaign)
{
  ShearTestSpec base = campaign_grains(600, 0.016); // H = V_s / (0.6 L W) = 11.6 mm, 7 <D>
  base.wall_friction = 0.3;
  base.time_step_factor = 0.3;
  base.max_relax_steps = 10000;
  base.preparation_friction = 0.3;
  base.travel = 0.0025;
  base.shear_velocity = 0.006; // I ~ 4e-3 over the 6 mm zone: a regression, not a figure
  base.zone_half_thickness = 0.003;

  constexpr int n_seeds = 6;
  const double stresses[2] = {200.0, 400.0};
  const double waters[2]   = {0.0, 0.01};
  // The two-point fit c = tau_0 (1 + a) - a tau_1 with a = sigma_0 / (sigma_1 - sigma_0).
  const double a = stresses[0] / (stresses[1] - stresses[0]);
  double tau[2][2] = {}, spread = 0.0;
  std::vector<double> c_dry_of_sample;
  for (int seed = 1; seed <= n_seeds; ++seed)
    {
      ShearTestSpec prep = base;
      // prepare_sample draws the diameters from seed and the places from seed + 1: seeds a
      // thousand apart keep the six samples' random streams apart.
      prep.seed       = static_cast<std::uint64_t>(1000 * seed + 1);
      prep.sample_out = ::testing::TempDir() + "/box_sample_" + std::to_string(seed) + ".txt";
      prep.travel     = 1e-5;
      prep.sheared_sample_out = ::testing::TempDir() + "/box_sheared.txt";
      run_shear_test(prep); // prepares and saves the sample, and the sample after its short travel
      if (seed == 1)
        {
          ShearBox end;
          end.load_sample(prep.sheared_sample_out);
          EXPECT_EQ(end.grains.size(), base.n_grains);
          // The shear stops at the first step that reaches the travel (a step is ~1e-5 s; 1 ms bounds it).
          EXPECT_GE(end.displacement, prep.travel);
          EXPECT_LT(end.displacement, prep.travel + prep.shear_velocity * 1e-3);
        }
      double tau_dry[2] = {};
      for (int k = 0; k < 2; ++k)
        for (int s = 0; s < 2; ++s)
          {
            ShearTestSpec spec = base;
            spec.sample_in     = prep.sample_out;
            spec.normal_stress = stresses[s];
            spec.water_content = waters[k];
            const auto r = run_shear_test(spec);
            ASSERT_FALSE(r.nan_seen);
            ASSERT_TRUE(std::isfinite(r.residual_shear_stress));
            tau[k][s] += r.residual_shear_stress / n_seeds;
            if (k == 0)
              tau_dry[s] = r.residual_shear_stress;
            spread = std::max(spread, r.residual_shear_stress_std);
            std::printf("seed %d w = %.3f sigma = %.0f Pa: tau = %.1f +- %.1f Pa, z = %.2f\n", seed, waters[k],
                        r.normal_stress, r.residual_shear_stress, r.residual_shear_stress_std, r.sample_end.z);
          }
      c_dry_of_sample.push_back((1 + a) * tau_dry[0] - a * tau_dry[1]);
    }
  // Friction from the dry runs: they are steady from ~1 mm of travel on, where the wet ones
  // are still in their post-peak softening (benchmarks/seed_table1/README.md), so that a wet
  // two-point slope over this short travel reads the softening as friction.
  const double tan_phi = (tau[0][1] - tau[0][0]) / (stresses[1] - stresses[0]);
  const double c_dry   = tau[0][0] - tan_phi * stresses[0];
  // The cohesion of the water: the wet excess over the dry strength at the same stresses, i.e.
  // c_wet - c_dry at the dry friction.
  const double c_water = 0.5 * (tau[1][0] - tau[0][0] + tau[1][1] - tau[0][1]);
  std::printf("dry: c = %.1f Pa, tan phi = %.3f; wet excess %.1f Pa; row scatter %.1f Pa\n", c_dry, tan_phi,
              c_water, spread);
  // The paper's eq. 5 puts the wet cohesion of these grains at ~70 Pa (z ~ 4.4, phi ~ 0.6,
  // tan phi ~ 0.55): require it clearly above zero, and the dry cohesion (zero in theory) below
  // half of it: a dry c above half the water's would mean the measurement cannot tell wet from
  // dry, which is what this test guards.
  EXPECT_GT(c_water, 30.0);
  EXPECT_LT(std::abs(c_dry), 0.5 * c_water);
  // And the dry cohesion is zero within its own scatter: the six samples' dry cohesions are
  // independent, so their mean (c_dry, the fit of the mean taus) has the standard error
  // std / sqrt(6); a two-sided t-test at the 5 % level with 5 degrees of freedom bounds
  // |c_dry| by t = 2.571 of it.
  double var = 0.0;
  for (const double ci : c_dry_of_sample)
    var += (ci - c_dry) * (ci - c_dry) / (n_seeds - 1);
  const double c_error = std::sqrt(var / n_seeds);
  EXPECT_LT(std::abs(c_dry), 2.571 * c_error) << "dry cohesion " << c_dry << " Pa, its standard error " << c_error;
  // Frictional spheres (mu = 0.3) between frames: the residual friction of sphere packings is
  // 0.3-0.45 in periodic shear, and the frames add 0.1-0.2 (more in a box of 10 <D>); outside
  // [0.3, 0.8] something is wrong with the forces or the stress measure, whatever the size.
  EXPECT_GT(tan_phi, 0.3);
  EXPECT_LT(tan_phi, 0.8);
}

// Bad input names the parameter, its value and what is allowed (InputError: exit code 2).
TEST(ShearBoxInput, RejectsBadParameters)
{
  ShearTestSpec s;
  s.normal_stress = -5.0;
  try
    {
      run_shear_test(s);
      FAIL() << "a negative normal stress was accepted";
    }
  catch (const InputError &e)
    {
      EXPECT_NE(std::string(e.what()).find("normal stress = -5"), std::string::npos) << e.what();
    }
  ShearBox b;
  b.grains.add(Vec3(0.01, 0.01, 0.01), 1e-3, 2600.0);
  EXPECT_THROW(b.set_time_step_factor(0.7), InputError);
  b.width = 0.004; // below 3 cut-offs
  b.set_time_step_factor(0.1);
  EXPECT_THROW(b.initialize(), InputError);
}

// Wetting at the rupture distance (WettingReach::rupture_distance) against an independent
// calculation: an O(N^2) search over every grain pair (minimum image in y, no neighbour list)
// and a bisection of its own for the share q at which q (sum of R_i + R_j over the contacts
// and the pairs with gap <= (q (R_i + R_j))^(1/3)) equals the water volume. The box must bridge
// exactly that set, with V_b = share (R_i + R_j), and hold all the water. Under the paper's
// rule (contacts) the same packing bridges its contacts only.
TEST(ShearBoxWater, WettingAtTheRuptureDistanceBridgesTheFixedPointSet)
{
  auto jittered_lattice = []() {
    ShearBox b;
    b.length = b.width = 0.012;
    b.split   = 0.005;
    b.plate_z = 0.0115;
    b.plate_fixed = true;
    b.gravity.setZero();
    std::uint64_t s = 12345;
    auto uniform = [&s]() { // a small LCG: the test must not depend on a library's generator
      s = s * 6364136223846793005ull + 1442695040888963407ull;
      return double(s >> 11) * 0x1.0p-53;
    };
    const double a = 1.0e-3; // lattice spacing: radii in [0.45, 0.55] mm touch or nearly
    for (int i = 0; i < 11; ++i)
      for (int j = 0; j < 12; ++j)
        for (int k = 0; k < 10; ++k)
          b.grains.add(Vec3((i + 0.8) * a + 0.05 * a * uniform(), (j + 0.5) * a + 0.05 * a * uniform(),
                            (k + 0.8) * a + 0.05 * a * uniform()),
                       0.45e-3 + 0.1e-3 * uniform(), 2600.0);
    b.set_time_step_factor(0.1);
    b.initialize();
    return b;
  };
  const double w = 0.02;
  ShearBox contacts = jittered_lattice(), reach = jittered_lattice();
  reach.wetting = WettingReach::rupture_distance;
  contacts.set_water_content(w);
  reach.set_water_content(w);

  // Independent: every grain pair, gaps with the minimum image along y.
  const Grains &g = reach.grains;
  const std::size_t n = g.size();
  std::vector<std::pair<double, double>> gap_rsum;
  double sum_contacts = 0.0;
  std::size_t n_touching = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      {
        Vec3 d = g.x[j] - g.x[i];
        d.y() -= reach.width * std::round(d.y() / reach.width);
        const double rs = g.r[i] + g.r[j], gap = d.norm() - rs;
        if (gap <= 0.0)
          sum_contacts += rs, ++n_touching;
        else
          gap_rsum.emplace_back(gap, rs);
      }
  ASSERT_GT(n_touching, 100u);
  const double total = w * 2600.0 * reach.solid_volume() / 1000.0;
  // No pair beyond the reach of the contacts' share (the largest share) can join.
  const double hi_share = total / sum_contacts;
  gap_rsum.erase(std::remove_if(gap_rsum.begin(), gap_rsum.end(),
                                [&](const auto &p) { return p.first > std::cbrt(hi_share * p.second); }),
                 gap_rsum.end());
  auto within = [&](double q, std::size_t *count) {
    double s = sum_contacts;
    std::size_t c = n_touching;
    for (const auto &[gap, rs] : gap_rsum)
      if (gap <= std::cbrt(q * rs))
        s += rs, ++c;
    if (count)
      *count = c;
    return s;
  };
  double lo = 0.0, hi = hi_share;
  for (int it = 0; it < 200; ++it)
    {
      const double q = 0.5 * (lo + hi);
      (q * within(q, nullptr) <= total ? lo : hi) = q;
    }
  std::size_t expected = 0;
  const double share = total / within(lo, &expected);

  std::size_t bridged = 0, bridged_contacts = 0;
  for (const auto &P : reach.pairs())
    if (P.wall < 0 && (P.state & Pair::has_bridge))
      {
        ++bridged;
        const double rs = g.r[P.i] + g.r[P.j];
        EXPECT_NEAR(P.bridge.volume, share * rs, 1e-12 * share * rs);
        EXPECT_LE(reach.branch(P).norm() - rs, P.bridge.law.rupture_distance);
      }
  for (const auto &P : contacts.pairs())
    bridged_contacts += P.wall < 0 && (P.state & Pair::has_bridge);
  std::printf("%zu contacts, %zu bridges at the rupture distance (expected %zu)\n", n_touching, bridged, expected);
  EXPECT_EQ(bridged, expected);
  EXPECT_EQ(bridged_contacts, n_touching);
  EXPECT_GT(bridged, n_touching + n_touching / 2) << "the reach adds pairs at a distance";
  EXPECT_NEAR(reach.water_in_bridges(), total, 1e-12 * total);
  EXPECT_NEAR(contacts.water_in_bridges(), total, 1e-12 * total);
}

// The near-pair list (ShearBox::near_margin_fraction) only skips pairs that cannot interact:
// a wet box sheared with it must follow the trajectory of the same box visiting its whole
// Verlet list (a margin far beyond the list's reach), bit for bit. The wet list reaches the
// bridges' rupture distance beyond contact, so the near list must be much shorter. A tight
// margin (0.02 of the skin) is drawn again many times between Verlet rebuilds: a bound on the
// grains' motion that let a pair reach contact unseen would show there.
TEST(ShearBoxNeighbours, NearListFollowsTheWholeListBitForBit)
{
  const ShearTestSpec spec = campaign_grains(300, 0.012);
  ShearBox deposited;
  deposited.material = spec.material;
  prepare_sample(deposited, spec);
  deposited.flange = 0.01;
  deposited.set_water_content(0.02);
  deposited.shear_velocity = 0.02; // fast, so that grains move and pairs come and go

  ShearBox near = deposited, tight = deposited, whole = deposited;
  tight.near_margin_fraction = 0.02;
  whole.near_margin_fraction = 1e6;
  const std::int64_t builds0 = tight.n_near_builds(), rebuilds0 = tight.n_rebuilds();
  double near_pairs = 0.0, list_pairs = 0.0;
  for (int k = 0; k < 40; ++k)
    {
      near.run(100);
      tight.run(100);
      whole.run(100);
      near_pairs += near.n_near_pairs();
      list_pairs += near.pairs().size();
    }
  EXPECT_LT(near_pairs, 0.7 * list_pairs);
  EXPECT_GE(tight.n_near_builds() - builds0, 5 * (tight.n_rebuilds() - rebuilds0 + 1));
  EXPECT_EQ(whole.n_near_pairs(), whole.pairs().size());
  ASSERT_GT(whole.n_bridges(), 0);
  for (const ShearBox *b : {&near, &tight})
    {
      EXPECT_EQ(b->n_bridges(), whole.n_bridges());
      EXPECT_EQ(b->n_contacts(), whole.n_contacts());
      for (std::size_t i = 0; i < b->grains.size(); ++i)
        for (int c = 0; c < 3; ++c)
          {
            ASSERT_EQ(b->grains.x[i][c], whole.grains.x[i][c]) << "grain " << i;
            ASSERT_EQ(b->grains.w[i][c], whole.grains.w[i][c]) << "grain " << i;
          }
      EXPECT_EQ(b->shear_stress(), whole.shear_stress());
      EXPECT_EQ(b->water_in_bridges(), whole.water_in_bridges());
    }
}
