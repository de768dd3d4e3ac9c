// Two grains (and small gases) through the whole engine: collision, bridges, energy.
#include <gtest/gtest.h>

#include <cmath>

#include "common.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
// Restitution of the linear spring-dashpot whose force is clamped at zero (our eq. 1): the
// contact ends when k delta + gamma d(delta)/dt = 0, before the overlap closes. Solving the
// damped oscillator delta(t) = -(v0/wd) e^{-bt} sin(wd t) gives tan(wd t*) = -2 b wd / (w0^2 - 2 b^2),
// t* in (pi/2, pi)/wd, and e = e^{-b t*} (cos(wd t*) - (b/wd) sin(wd t*)) in magnitude.
double clamped_restitution(double k, double gamma, double m_eff)
{
  const double w0 = std::sqrt(k / m_eff), b = gamma / (2 * m_eff), wd = std::sqrt(w0 * w0 - b * b);
  double t = std::atan2(-2 * b * wd, w0 * w0 - 2 * b * b);
  if (t < 0) // tan has period pi: the root sought lies in (pi/2, pi)
    t += law::pi;
  t /= wd;
  return std::abs(std::exp(-b * t) * (std::cos(wd * t) - b / wd * std::sin(wd * t)));
}

double measured_restitution(double e, double dt_factor, double r1, double r2)
{
  const double v0 = 0.05;
  PeriodicCell c = box_with({{Vec3(0.005, 0.01, 0.01), r1}, {Vec3(0.005 + r1 + r2 + 1e-5, 0.01, 0.01), r2}}, 0.02, dt_factor);
  c.material.damping_ratio = law::damping_ratio_from_restitution(e);
  c.material.friction = 0.0;
  c.initialize();
  c.grains.v[0] = Vec3(v0, 0, 0);
  c.grains.v[1] = Vec3(-v0, 0, 0);
  bool touched = false;
  for (int k = 0; k < 200000; ++k)
    {
      c.run(1);
      const double gap = (c.grains.x[1] - c.grains.x[0]).norm() - r1 - r2;
      touched |= gap < 0;
      if (touched && gap > 0)
        break;
    }
  return (c.grains.v[1][0] - c.grains.v[0][0]) / (2 * v0);
}
} // namespace

TEST(TwoGrains, RestitutionMatchesClampedClosedForm)
{
  for (double e : {0.5, 0.9})
    for (auto [r1, r2] : {std::pair{1e-3, 1e-3}, std::pair{0.6e-3, 1e-3}})
      {
        const double m1 = 2600 * 4.0 / 3 * law::pi * std::pow(r1, 3), m2 = 2600 * 4.0 / 3 * law::pi * std::pow(r2, 3);
        const double meff = m1 * m2 / (m1 + m2);
        const double gamma = law::normal_damping(law::damping_ratio_from_restitution(e), m1, m2, 1e4);
        const double ref = clamped_restitution(1e4, gamma, meff);
        // Leapfrog errors are O(dt / t_c): check the error is small and shrinks with dt.
        const double err_coarse = std::abs(measured_restitution(e, 0.04, r1, r2) - ref);
        const double err_fine   = std::abs(measured_restitution(e, 0.01, r1, r2) - ref);
        EXPECT_LT(err_fine, 5e-3 * ref) << "e = " << e;
        EXPECT_LT(err_fine, err_coarse + 1e-4) << "e = " << e;
        // The clamp ends the contact before the overlap closes, which can only raise e; with
        // little damping it barely acts.
        EXPECT_GT(ref, e);
        if (e > 0.8)
          {
            EXPECT_LT(ref - e, 5e-3);
          }
      }
}

TEST(TwoGrains, UnequalDensitiesConserveMomentumAndKeepTheRestitution)
{
  // Equal radii, glass (2600 kg/m^3) against steel (7800): each grain's own mass enters the
  // motion and the pair's dashpot, gamma_n = 2 zeta sqrt(m_eff k_n) with m_eff = m1 m2 / (m1 + m2).
  const double r = 1e-3, v0 = 0.05, e = 0.5, rho1 = 2600, rho2 = 7800;
  PeriodicCell c;
  c.h = 0.02 * Mat3::Identity();
  c.grains.add(Vec3(0.005, 0.01, 0.01), r, rho1);
  c.grains.add(Vec3(0.005 + 2 * r + 1e-5, 0.01, 0.01), r, rho2);
  c.set_time_step_factor(0.01);
  c.material.damping_ratio = law::damping_ratio_from_restitution(e);
  c.material.friction      = 0.0;
  c.initialize();
  c.grains.v[0] = Vec3(v0, 0, 0);
  c.grains.v[1] = Vec3(-v0, 0, 0);
  const double m1 = c.grains.m[0], m2 = c.grains.m[1];
  EXPECT_NEAR(m2 / m1, rho2 / rho1, 1e-12 * rho2 / rho1);
  bool touched = false;
  for (int k = 0; k < 200000; ++k)
    {
      c.run(1);
      const double gap = (c.grains.x[1] - c.grains.x[0]).norm() - 2 * r;
      touched |= gap < 0;
      if (touched && gap > 0)
        break;
    }
  ASSERT_TRUE(touched);
  const double p0 = (m1 - m2) * v0, p1 = m1 * c.grains.v[0][0] + m2 * c.grains.v[1][0];
  EXPECT_NEAR(p1, p0, 1e-12 * m2 * v0); // equal and opposite pair forces
  const double meff  = m1 * m2 / (m1 + m2);
  const double gamma = law::normal_damping(c.material.damping_ratio, m1, m2, c.material.normal_stiffness);
  const double ref   = clamped_restitution(c.material.normal_stiffness, gamma, meff);
  const double measured = (c.grains.v[1][0] - c.grains.v[0][0]) / (2 * v0);
  EXPECT_LT(std::abs(measured - ref), 5e-3 * ref); // the bound of the equal-density test at this dt
  // The light grain goes back, the heavy one carries on: both move at the centre of mass's
  // velocity minus their share of the restituted relative velocity.
  const double v_cm = p0 / (m1 + m2);
  EXPECT_LT(c.grains.v[0][0], 0.0);
  EXPECT_NEAR(c.grains.v[0][0], v_cm - measured * 2 * v0 * m2 / (m1 + m2), 1e-9 * v0);
  EXPECT_NEAR(c.grains.v[1][0], v_cm + measured * 2 * v0 * m1 / (m1 + m2), 1e-9 * v0);
}

TEST(TwoGrains, CapillaryForceAndRuptureAtLianDistance)
{
  for (auto [r1, r2] : {std::pair{1e-3, 1e-3}, std::pair{0.5e-3, 1.5e-3}})
    {
      // Touching pair (slight overlap) wetted, then pulled apart slowly at constant speed.
      PeriodicCell c = box_with({{Vec3(0.008, 0.01, 0.01), r1}, {Vec3(0.008 + r1 + r2 - 1e-7, 0.01, 0.01), r2}});
      c.material.friction = 0.0;
      c.initialize();
      c.set_water_content(1e-3);
      ASSERT_EQ(c.bridges().size(), c.pairs().size());
      ASSERT_NEAR(c.water_in_bridges(), c.water.total, 1e-15 * c.water.total);
      const double V = c.water.total;
      const auto   ref_law = law::soulie_bridge(r1, r2, V, c.material.surface_tension, 0.0);
      const double rupture = std::cbrt(V); // eq. 4, theta = 0
      // Hold grains on prescribed motion: reset velocities each step so forces are measured.
      const double speed = 5e-3; // [m/s], each grain
      double last_gap_with_bridge = -1, first_gap_without = -1;
      for (int k = 0; k < 1000000 && first_gap_without < 0; ++k)
        {
          c.grains.v[0] = Vec3(-speed, 0, 0);
          c.grains.v[1] = Vec3(speed, 0, 0);
          c.grains.w[0].setZero();
          c.grains.w[1].setZero();
          const double gap = (c.grains.x[1] - c.grains.x[0]).norm() - r1 - r2;
          c.run(1);
          if (c.n_bridges() == 1)
            {
              last_gap_with_bridge = gap;
              if (gap > 0)
                {
                  // attractive capillary force on grain 1 (pulled back, -x), against eq. 3
                  const double fref = law::capillary_force(ref_law, gap);
                  const double fc = c.grains.f[1][0];
                  ASSERT_NEAR(fc, fref, 1e-10 * std::abs(fref)) << "gap " << gap;
                }
            }
          else
            first_gap_without = gap;
        }
      EXPECT_LE(last_gap_with_bridge, rupture);
      EXPECT_GT(first_gap_without, rupture);
      // one step opens the gap by 2 speed dt: the break happens within that of delta_0
      EXPECT_LT(first_gap_without - rupture, 2 * speed * c.dt * 1.01);
      EXPECT_NEAR(c.water.free, V, 1e-15 * V); // water back to the free reservoir
      EXPECT_EQ(c.water.ruptured, 1);
    }
}

TEST(TwoGrains, BridgeFormsOnlyAtContact)
{
  const double r = 1e-3;
  // Pair 0-1 touches and takes all the water; grain 2 sits at a distance from grain 0.
  PeriodicCell c = box_with({{Vec3(0.010, 0.010, 0.010), r}, {Vec3(0.010 + 2 * r - 1e-7, 0.010, 0.010), r},
                             {Vec3(0.010 - 2 * r - 2e-5, 0.010, 0.010), r}});
  c.material.friction = 0.0;
  c.initialize();
  c.set_water_content(1e-4);
  EXPECT_EQ(c.water_in_bridges() > 0, true);
  const double V = c.water.total;
  // Break the 0-1 bridge: move grain 1 far away (beyond the rupture distance).
  c.grains.x[1] += Vec3(0, 0.004, 0);
  c.run(1);
  ASSERT_NEAR(c.water.free, V, 1e-15 * V);
  // Grain 2 approaches 0 but stops before contact: no bridge at a distance.
  for (int k = 0; k < 2000; ++k)
    {
      c.grains.v[2] = Vec3(1e-5 / (2000 * c.dt), 0, 0); // 10 um in 2000 steps
      c.grains.v[0].setZero();
      c.run(1);
    }
  EXPECT_GT((c.grains.x[2] - c.grains.x[0]).norm() - 2 * r, 0.0);
  EXPECT_EQ(c.n_bridges(), 0);
  // Now it touches: the bridge forms with its share, taken from the free water.
  for (int k = 0; k < 3000 && c.n_bridges() == 0; ++k)
    {
      c.grains.v[2] = Vec3(1e-2, 0, 0);
      c.grains.v[0].setZero();
      c.run(1);
    }
  EXPECT_EQ(c.n_bridges(), 1);
  EXPECT_NEAR(c.water_in_bridges() + c.water.free, V, 1e-15 * V); // water conserved
}

TEST(TwoGrains, NoEnergyGainWithoutDamping)
{
  // Elastic frictionless gas: leapfrog is symplectic, so total energy may oscillate by O(dt^2)
  // during collisions but must not drift. 64 grains, 1e5 steps.
  PeriodicCell c;
  Random rng(3);
  SizeSpec sizes;
  make_gas(c, sample_diameters(sizes, 64, rng), 2600, 0.35, rng);
  c.material.damping_ratio = 0.0;
  c.material.friction = 0.0;
  c.set_time_step_factor(0.1);
  c.initialize();
  for (auto &v : c.grains.v)
    v = Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 0.1;
  auto energy = [&] { return c.kinetic_energy() + c.elastic_energy(); };
  c.run(1);
  const double e0 = energy();
  double e_max = e0, e_min = e0;
  for (int k = 0; k < 100; ++k)
    {
      c.run(1000);
      e_max = std::max(e_max, energy());
      e_min = std::min(e_min, energy());
    }
  // Bound: the half-step kinetic energy of leapfrog differs from the true energy by
  // ~ (w dt)^2 / 8 of the energy in contact, w dt = 0.1 * sqrt(2 m_min/m_eff) <~ 0.2.
  EXPECT_LT((e_max - e0) / e0, 5e-3);
  EXPECT_LT((e0 - e_min) / e0, 5e-3);
  EXPECT_GT(c.n_rebuilds(), 1); // the gas moved enough to exercise the neighbour list
}
