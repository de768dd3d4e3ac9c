// Invariances of the periodic cell and correctness of its neighbour search.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "common.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
double stress_scale(const PeriodicCell &c) { return std::abs(mean_pressure(c.stress())); }

// Identifies an image pair by its Cartesian branch, rounded to 1 nm (basis independent).
std::set<std::tuple<int, int, long, long, long>> keyed(const std::multimap<std::pair<int, int>, Vec3> &pairs)
{
  std::set<std::tuple<int, int, long, long, long>> out;
  for (const auto &[ij, l] : pairs)
    out.emplace(ij.first, ij.second, std::lround(l[0] * 1e9), std::lround(l[1] * 1e9), std::lround(l[2] * 1e9));
  return out;
}

std::set<std::tuple<int, int, long, long, long>> listed_pairs(const PeriodicCell &c, double extra)
{
  std::set<std::tuple<int, int, long, long, long>> out;
  for (const auto &p : c.pairs())
    {
      const Vec3 l = c.branch(p);
      const double lim = c.grains.r[p.i] + c.grains.r[p.j] + extra;
      if (l.squaredNorm() < lim * lim)
        out.emplace(p.i, p.j, std::lround(l[0] * 1e9), std::lround(l[1] * 1e9), std::lround(l[2] * 1e9));
    }
  return out;
}
} // namespace

TEST(PeriodicCell, TranslationChangesNothing)
{
  PeriodicCell a = loaded_packing();
  PeriodicCell b = a;
  Random rng(11);
  const Vec3 shift = a.h * Vec3(rng.uniform(), rng.uniform(), rng.uniform()) * 3.7;
  for (auto &x : b.grains.x)
    x += shift;
  b.rebuild_neighbours();
  a.rebuild_neighbours();
  a.run(50);
  b.run(50);
  const double s = stress_scale(a);
  ASSERT_GT(s, 100.0);
  EXPECT_LT((a.stress() - b.stress()).norm(), 1e-9 * s);
  // Net forces are near zero at equilibrium: compare with the contact force scale p <D>^2.
  // Translating changes positions by round-off (~1e-18 m here), times k_n = 1e4 N/m.
  const double d_mean = mean_diameter(a.grains);
  const double f_scale = s * d_mean * d_mean;
  double dmax = 0;
  for (std::size_t i = 0; i < a.grains.size(); ++i)
    dmax = std::max(dmax, (a.grains.f[i] - b.grains.f[i]).norm());
  EXPECT_LT(dmax, 1e-8 * f_scale);
}

TEST(PeriodicCell, RigidRotationRotatesStressAndCreatesNone)
{
  PeriodicCell ref = loaded_packing();
  PeriodicCell rot = ref;
  const Vec3   axis = Vec3(1, 2, 3).normalized();
  const double omega = 20.0; // rad/s
  Mat3 W;
  W << 0, -axis[2], axis[1], axis[2], 0, -axis[0], -axis[1], axis[0], 0;
  rot.L = omega * W;
  const int n = 5000;
  ref.run(n);
  rot.run(n);
  const double angle = omega * n * rot.dt;
  ASSERT_GT(angle, 0.05);
  const Mat3 R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
  const Mat3 expected = R * ref.stress() * R.transpose();
  const double s = stress_scale(ref);
  // The rotation is integrated to second order per step; the tangential springs follow the
  // spin to first order: 1e-3 of p over a rotation of ~0.1 rad covers both.
  EXPECT_LT((rot.stress() - expected).norm(), 1e-3 * s) << "angle " << angle;
  EXPECT_NEAR(rot.volume(), ref.volume(), 1e-9 * ref.volume());
}

TEST(PeriodicCell, AffineStrainOfGasGivesNoStressNoFluctuation)
{
  PeriodicCell c;
  Random rng(5);
  SizeSpec sizes;
  make_gas(c, sample_diameters(sizes, 100, rng), 2600, 0.05, rng);
  c.set_time_step_factor(0.1);
  c.initialize();
  c.L << 0.3, 2.0, -0.5, 0.1, -0.2, 0.7, 0.4, -1.0, 0.1;
  c.run(200); // strain ~ 1e-3: no grain can reach another at solid fraction 0.05
  ASSERT_EQ(c.n_contacts(), 0);
  EXPECT_EQ(c.stress().norm(), 0.0);
  for (const auto &v : c.grains.v)
    EXPECT_EQ(v.norm(), 0.0);
}

TEST(PeriodicCell, PairsAcrossFacesEdgesCorners)
{
  const double side = 0.01, r = 1e-3, eps = 0.1e-3;
  // grain 0 near the origin; grain 1 near the face, edge or corner across the boundary
  for (const Vec3 &dir : {Vec3(1, 0, 0), Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(1, -1, 0)})
    {
      const Vec3 d = dir.normalized();
      const Vec3 x0 = Vec3::Constant(0.5 * side) - 0.5 * side * dir + 0.5 * (2 * r - eps) * d;
      Vec3 x1 = x0 - (2 * r - eps) * d; // overlapping by eps through the boundary
      for (int k = 0; k < 3; ++k)
        x1[k] = std::fmod(x1[k] + side, side);
      PeriodicCell c = box_with({{x0, r}, {x1, r}}, side, 0.1);
      c.initialize();
      c.run(1);
      EXPECT_EQ(c.n_contacts(), 1) << dir.transpose();
      // repulsive force along the branch through the boundary
      EXPECT_NEAR(c.grains.f[0].norm(), c.material.normal_stiffness * eps, 1e-6 * c.material.normal_stiffness * eps);
      EXPECT_GT(c.grains.f[0].dot(d), 0.0);
    }
}

TEST(PeriodicCell, NeighbourSearchMatchesBruteForceAtLargeShear)
{
  // Dense-ish gas sheared to gamma = 10 (and a general stretch-and-spin gradient): after every
  // rebuild the list must hold every pair within R_i + R_j + range + skin.
  for (int variant = 0; variant < 2; ++variant)
    {
      PeriodicCell c;
      Random rng(9 + variant);
      SizeSpec sizes;
      sizes.d_min = variant ? 0.2e-3 : 1e-3; // diameter ratio 10 in the second variant
      make_gas(c, sample_diameters(sizes, 120, rng), 2600, 0.25, rng);
      c.set_time_step_factor(0.1);
      c.material.friction = 0.0;
      c.initialize();
      const Mat3 h0 = c.h;
      if (variant == 0)
        c.L(0, 1) = 10.0 / (2000 * c.dt);
      else
        c.L << 0.0, 1.5, 0.2, -0.5, 0.1, 0.3, 0.2, 0.8, -0.1, c.L /= 2000 * c.dt;
      Mat3 F = Mat3::Identity();
      const Mat3 Ldt = c.L * c.dt;
      const Mat3 A = Mat3::Identity() + Ldt + 0.5 * Ldt * Ldt;
      for (int k = 0; k < 2000; ++k)
        {
          c.run(1);
          F = A * F;
          if (k % 250 == 249)
            {
              // the reduced cell spans the lattice of the deformed original
              const Mat3 M = c.h.inverse() * (F * h0);
              EXPECT_LT((M - M.array().round().matrix()).norm(), 1e-6);
              c.rebuild_neighbours();
              const double extra = 0.5 * 0.15 * 2 * 1e-3 * 0.5; // well inside the skin
              const auto bf = keyed(brute_force_pairs(c, F * h0, variant == 0 ? 12 : 8, extra));
              const auto ls = listed_pairs(c, extra);
              EXPECT_EQ(bf, ls) << "variant " << variant << " step " << k;
            }
        }
      EXPECT_GT(c.n_rebuilds(), 10);
    }
}

TEST(PeriodicCell, StressSymmetricAtEquilibrium)
{
  // With friction, each contact's f (x) l has a skew part; the Love-Weber sum of them is the sum
  // of the grains' net torques, so it vanishes only when every grain is in moment equilibrium.
  // (The frictionless preparation is symmetric contact by contact, which would prove nothing.)
  PeriodicCell c = loaded_packing();
  c.material.friction             = 0.5;
  c.material.tangential_law       = TangentialLaw::cundall_strack;
  c.material.tangential_stiffness = 2.0 / 7.0 * c.material.normal_stiffness;
  const auto skew = [&c] { return (c.stress() - c.stress().transpose()).norm() / c.stress().norm(); };
  c.L.setZero();
  c.L(0, 1) = 50.0; // fast shear: contacts slide and grains spin, far from equilibrium
  c.run(2000);
  EXPECT_GT(c.n_sliding(), 0);
  const double sheared = skew();
  EXPECT_GT(sheared, 1e-5); // measured 1.9e-3: the check below can tell
  c.L.setZero();
  c.local_damping = 0.7; // relaxation at fixed cell
  c.run(8000);
  EXPECT_LT(c.unbalanced_force_ratio(), 1e-6);
  // Measured 2e-11 at an unbalanced force ratio of 8e-10: the skew part follows the residual
  // torques, and 1e-7 leaves two orders of magnitude for another CPU's path to equilibrium.
  EXPECT_LT(skew(), 1e-7) << "sheared: " << sheared;
}

namespace
{
/// Runs `base` with near-list margins 0 (drawn every step: every list pair tested every step,
/// as without the near list), 0.02, 0.1 and 1e9 (never trimmed) and expects the same state bit
/// for bit; returns the margin-0 run.
PeriodicCell same_at_every_margin(const PeriodicCell &base, int steps, const std::string &scene)
{
  const std::vector<double> margins = {0.0, 0.02, 0.1, 1e9};
  std::vector<PeriodicCell> runs;
  for (double m : margins)
    {
      PeriodicCell c = base;
      c.near_margin_fraction = m;
      c.run(steps);
      runs.push_back(c);
    }
  const PeriodicCell &every_step = runs[0];
  EXPECT_GE(every_step.n_near_builds() - base.n_near_builds(), steps) << scene;
  EXPECT_GT(runs[1].n_near_builds() - base.n_near_builds(), 20) << scene; // redrawn often
  for (std::size_t k = 1; k < runs.size(); ++k)
    {
      const PeriodicCell &c = runs[k];
      const std::string what = scene + ", margin " + std::to_string(margins[k]);
      EXPECT_EQ(c.n_contacts(), every_step.n_contacts()) << what;
      EXPECT_EQ(c.n_bridges(), every_step.n_bridges()) << what;
      EXPECT_TRUE(c.stress() == every_step.stress()) << what;
      bool same = true;
      for (std::size_t i = 0; i < c.grains.size(); ++i)
        same = same && c.grains.x[i] == every_step.grains.x[i] && c.grains.w[i] == every_step.grains.w[i];
      EXPECT_TRUE(same) << what;
    }
  return every_step;
}
} // namespace

TEST(PeriodicCell, NearListMarginChangesNoResult)
{
  // The near-pair list only spares the contact test of pairs that cannot touch before it is
  // drawn again. Four scenes, each through many redraws: a loaded packing sheared fast, dry
  // and wet (bridges held at a distance); the dry packing at a fixed cell, its grains sent
  // off at random, where only the grains' own motion expires the list; and a gas at rest
  // compressed affinely, where only the cell's deformation does until grains touch. Measured:
  // without the displacement term of the expiry bound all four scenes differ, without the
  // affine term the gas does.
  const int steps = 3000;
  for (int wet = 0; wet < 2; ++wet)
    {
      PeriodicCell base = loaded_packing();
      if (wet)
        {
          base.material.tangential_law       = TangentialLaw::viscous_coulomb;
          base.material.tangential_viscosity = 0.5 * base.grains.min_mass() / (14.0 * base.dt);
          base.set_water_content(0.01);
        }
      base.L.setZero();
      base.L(0, 1) = 0.3 / (steps * base.dt);   // shear strain 0.3
      base.L(1, 1) = -0.02 / (steps * base.dt); // and 2 % compression
      const PeriodicCell run = same_at_every_margin(base, steps, wet ? "wet packing" : "dry packing");
      EXPECT_GE(run.n_rebuilds() - base.n_rebuilds(), 2);
      if (wet)
        {
          EXPECT_GT(run.n_bridges(), run.n_contacts() / 2);
        }
    }
  {
    PeriodicCell shaken = loaded_packing();
    shaken.L.setZero();
    Random       kick(3);
    const double speed = 0.1 * 1.5e-3 / (steps * shaken.dt); // about 0.1 <D> in the run
    for (auto &v : shaken.grains.v)
      v = speed * Vec3(kick.normal(), kick.normal(), kick.normal());
    const PeriodicCell run = same_at_every_margin(shaken, steps, "shaken packing");
    EXPECT_GT(run.n_contacts(), 0);
  }
  PeriodicCell gas;
  Random rng(11);
  make_gas(gas, sample_diameters(SizeSpec{}, 150, rng), 2600, 0.3, rng);
  gas.set_time_step_factor(0.1);
  gas.initialize();
  gas.L = Mat3::Identity() * (-0.1 / (steps * gas.dt)); // 10 % shorter in every direction
  const PeriodicCell run = same_at_every_margin(gas, steps, "compressed gas");
  EXPECT_GT(run.n_contacts(), 0);
}

// The kinetic part of the stress, -(1/V) sum m v (x) v (v the fluctuating velocities), on a
// contact-free gas whose velocities are known: it is exactly that, and absent unless asked.
TEST(PeriodicCell, KineticStressOfAGasIsMinusTheMomentumFluxOverTheVolume)
{
  PeriodicCell c = box_with({{Vec3(0.002, 0.002, 0.002), 1e-3},
                             {Vec3(0.008, 0.003, 0.006), 0.7e-3},
                             {Vec3(0.004, 0.008, 0.009), 1.2e-3}},
                            0.012);
  c.material.friction = 0.0;
  c.initialize();
  const std::vector<Vec3> v = {Vec3(0.01, -0.02, 0.005), Vec3(-0.03, 0.01, 0.02), Vec3(0.0, 0.015, -0.01)};
  Mat3 flux = Mat3::Zero();
  for (std::size_t i = 0; i < 3; ++i)
    {
      c.grains.v[i] = v[i];
      flux += c.grains.m[i] * v[i] * v[i].transpose();
    }
  c.kinetic_stress = true;
  c.run(1); // no contact: the velocities do not change
  EXPECT_EQ(c.n_contacts(), 0);
  const Mat3 expected = -flux / c.volume();
  EXPECT_LT((c.stress() - expected).norm(), 1e-14 * expected.norm());
  c.kinetic_stress = false;
  c.run(1);
  EXPECT_EQ(c.stress().norm(), 0.0);
}

// Without friction the kernel leaves the spins, springs and torques out. What it computes must
// be what the full kernel gives at a friction too small to matter (1e-100: its tangential forces
// are below the round-off of the normal ones), and the spins must never change.
TEST(PeriodicCell, FrictionlessKernelMatchesTheFullOneAndLeavesTheSpins)
{
  PeriodicCell base = loaded_packing();
  base.L.setZero();
  base.L(0, 1) = 0.5;
  for (std::size_t i = 0; i < base.grains.size(); ++i)
    base.grains.w[i] = Vec3(std::sin(1.0 * i), std::cos(2.0 * i), 0.5) * 10.0; // [rad/s]
  PeriodicCell none = base, full = base;
  none.material.friction = 0.0;
  full.material.friction = 1e-100;
  none.run(1);
  full.run(1);
  double f_scale = 0.0, f_diff = 0.0;
  for (std::size_t i = 0; i < base.grains.size(); ++i)
    {
      f_scale = std::max(f_scale, full.grains.f[i].norm());
      f_diff  = std::max(f_diff, (none.grains.f[i] - full.grains.f[i]).norm());
      EXPECT_EQ(none.grains.t[i].norm(), 0.0);
    }
  // The same forces to round-off: the two kernels fuse their multiply-adds differently.
  EXPECT_LT(f_diff, 1e-12 * f_scale);
  EXPECT_LT((none.stress() - full.stress()).norm(), 1e-12 * full.stress().norm());
  EXPECT_EQ(none.n_contacts(), full.n_contacts());
  // Every contact on a cone of zero opening slides.
  EXPECT_EQ(none.n_sliding(), none.n_contacts());
  // Over a shear of 1000 steps the spins stay exactly as they were, and no spring builds up.
  none.run(1000);
  EXPECT_EQ(none.grains.w, base.grains.w);
  for (const Pair &P : none.pairs())
    if (P.state & Pair::in_contact)
      {
        EXPECT_EQ(P.u_t.norm(), 0.0);
      }
}
