// The wall-bounded direct shear box: wall contacts against closed forms, then a reduced
// campaign (2 water contents x 2 normal stresses) checking what must hold at any size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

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

// Reduced campaign: a few hundred grains, 2 water contents x 2 normal stresses, one sample.
TEST(ShearBoxCampaign, CohesionAndFrictionOfAReducedCampaign)
{
  ShearTestSpec base;
  base.n_grains = 600;
  base.length = base.width = 0.016; // H = V_s / (0.6 L W) = 11.6 mm, 7 <D>
  base.sizes.d_min = 0.8e-3;
  base.sizes.d_max = 2.5e-3;
  // The campaign's grain parameters (benchmarks/seed_table1/README.md).
  base.material.normal_stiffness = 400.0;
  base.material.friction = 0.3;
  base.material.tangential_law = TangentialLaw::cundall_strack;
  base.material.tangential_stiffness = 2.0 / 7.0 * 400.0;
  base.material.damping_ratio = law::damping_ratio_from_restitution(0.5);
  base.wall_friction = 0.3;
  base.time_step_factor = 0.3;
  base.max_relax_steps = 10000;
  base.preparation_friction = 0.3;
  base.travel = 0.0025;
  base.shear_velocity = 0.006; // I ~ 4e-3 over the 6 mm zone: a regression, not a figure
  base.zone_half_thickness = 0.003;
  base.sample_out = ::testing::TempDir() + "/box_sample.txt";
  ShearTestSpec prep = base;
  prep.travel = 1e-5;
  prep.sheared_sample_out = ::testing::TempDir() + "/box_sheared.txt";
  run_shear_test(prep); // prepares and saves the sample, and the sample after its short travel
  {
    ShearBox end;
    end.load_sample(prep.sheared_sample_out);
    EXPECT_EQ(end.grains.size(), base.n_grains);
    // The shear stops at the first step that reaches the travel (a step is ~1e-5 s; 1 ms bounds it).
    EXPECT_GE(end.displacement, prep.travel);
    EXPECT_LT(end.displacement, prep.travel + prep.shear_velocity * 1e-3);
  }
  base.sample_out.clear();
  base.sample_in = ::testing::TempDir() + "/box_sample.txt";

  const double stresses[2] = {200.0, 400.0};
  const double waters[2]   = {0.0, 0.01};
  double c[2], tan_phi[2], spread = 0.0, tau_std[2][2];
  for (int k = 0; k < 2; ++k)
    {
      double tau[2];
      for (int s = 0; s < 2; ++s)
        {
          ShearTestSpec spec = base;
          spec.normal_stress = stresses[s];
          spec.water_content = waters[k];
          const auto r = run_shear_test(spec);
          ASSERT_FALSE(r.nan_seen);
          ASSERT_TRUE(std::isfinite(r.residual_shear_stress));
          tau[s] = r.residual_shear_stress;
          spread = std::max(spread, r.residual_shear_stress_std);
          tau_std[k][s] = r.residual_shear_stress_std;
          std::printf("w = %.3f sigma = %.0f Pa: tau = %.1f +- %.1f Pa, z = %.2f\n", waters[k],
                      r.normal_stress, tau[s], r.residual_shear_stress_std, r.sample_end.z);
        }
      tan_phi[k] = (tau[1] - tau[0]) / (stresses[1] - stresses[0]);
      c[k]       = tau[0] - tan_phi[k] * stresses[0];
    }
  std::printf("dry: c = %.1f Pa tan phi = %.3f; wet: c = %.1f Pa tan phi = %.3f; row scatter %.1f Pa\n",
              c[0], tan_phi[0], c[1], tan_phi[1], spread);
  // The paper's eq. 5 puts the wet cohesion of these grains at ~70 Pa (z ~ 4.4, phi ~ 0.6,
  // tan phi ~ 0.55): require it clearly above zero, and the dry cohesion (zero in theory) below
  // half of it. The bound is set by the scatter of a 600-grain box: row means vary by +-20-70 Pa
  // and a two-point fit doubles that in c; a dry c above c_wet / 2 would mean the measurement
  // cannot tell wet from dry, which is what this test guards.
  EXPECT_GT(c[1], 30.0);
  EXPECT_LT(std::abs(c[0]), 0.5 * c[1]);
  // And the dry cohesion is zero within its own scatter. The two-point fit gives
  // c = tau_0 (1 + a) - a tau_1 with a = sigma_0 / (sigma_1 - sigma_0); each tau is the mean of a
  // correlated series whose standard error is at most the series' standard deviation, so
  // sqrt((1 + a)^2 s_0^2 + a^2 s_1^2) bounds the standard error of c from above (measured: c = 29 Pa
  // against 47 Pa). Two of those is the bound.
  const double a       = stresses[0] / (stresses[1] - stresses[0]);
  const double c_error = std::hypot((1 + a) * tau_std[0][0], a * tau_std[0][1]);
  EXPECT_LT(std::abs(c[0]), 2.0 * c_error) << "dry cohesion " << c[0] << " Pa, its standard error at most " << c_error;
  // Frictional spheres (mu = 0.3) between frames: the residual friction of sphere packings is
  // 0.3-0.45 in periodic shear, and the frames add 0.1-0.2; outside [0.3, 0.8] something is
  // wrong with the forces or the stress measure, whatever the size.
  for (double t : tan_phi)
    {
      EXPECT_GT(t, 0.3);
      EXPECT_LT(t, 0.8);
    }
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
