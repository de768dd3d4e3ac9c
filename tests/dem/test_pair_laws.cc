// Pair laws against closed forms and independent evaluations (no scene needed).
#include <gtest/gtest.h>

#include <cmath>

#include "dem/pair_laws.h"

using namespace meniscus::dem;
using namespace meniscus::dem::law;

// eq. 3 written out directly from the paper, as an independent evaluation.
static double soulie_reference(double ra, double rb, double V, double gamma, double theta, double gap)
{
  const double R1 = std::min(ra, rb), R2 = std::max(ra, rb);
  const double v = V / std::pow(R2, 3);
  const double A = -1.1 * std::pow(v, -0.53);
  const double B = (-0.148 * std::log(v) - 0.96) * theta * theta - 0.0082 * std::log(v) + 0.48;
  const double C = 0.0018 * std::log(v) + 0.078;
  if (gap <= 0)
    return -pi * gamma * std::sqrt(R1 * R2) * (std::exp(B) + C);
  return -pi * gamma * std::sqrt(R1 * R2) * (std::exp(A * gap / R2 + B) + C);
}

TEST(PairLaws, RestitutionDampingRatioRoundTrip)
{
  // Unclamped linear spring-dashpot: e = exp(-zeta pi / sqrt(1 - zeta^2)).
  for (double e : {0.1, 0.5, 0.9, 0.99})
    {
      const double z = damping_ratio_from_restitution(e);
      EXPECT_NEAR(std::exp(-z * pi / std::sqrt(1 - z * z)), e, 1e-14);
    }
  EXPECT_EQ(damping_ratio_from_restitution(1.0), 0.0);
}

TEST(PairLaws, NormalForceNeverTensile)
{
  EXPECT_DOUBLE_EQ(normal_spring_dashpot(1e4, 0.1, -1e-6, 0.0), 1e-2);
  EXPECT_DOUBLE_EQ(normal_spring_dashpot(1e4, 0.1, -1e-6, 1.0), 0.0); // fast separation: clamped
  EXPECT_GT(normal_spring_dashpot(1e4, 0.1, -1e-6, -1.0), 1e-2);       // approach: damping adds
}

TEST(PairLaws, CapillaryMatchesIndependentFormula)
{
  const double gamma = 0.073;
  for (double theta : {0.0, 0.3})
    for (auto [ra, rb] : {std::pair{1e-3, 1e-3}, std::pair{0.5e-3, 1.2e-3}, std::pair{1.2e-3, 0.4e-3}})
      for (double v : {1e-4, 1e-3, 1e-2, 5e-2})
        {
          const double V = v * std::pow(std::max(ra, rb), 3);
          const auto   b = soulie_bridge(ra, rb, V, gamma, theta);
          EXPECT_DOUBLE_EQ(b.rupture_distance, (1 + 0.5 * theta) * std::cbrt(V));
          for (double frac : {-0.5, 0.0, 0.1, 0.5, 0.99})
            {
              const double gap = frac * b.rupture_distance;
              const double ref = soulie_reference(ra, rb, V, gamma, theta, gap);
              EXPECT_NEAR(capillary_force(b, gap), ref, 1e-12 * std::abs(ref)) << ra << " " << rb << " " << v << " " << gap;
            }
        }
}

TEST(PairLaws, CapillaryPhysicsNotesExample)
{
  // physics-notes §2: v = 1e-3, theta = 0 gives exp(B) + C = 1.776 (given to 4 digits).
  const double R = 1e-3;
  const auto   b = soulie_bridge(R, R, 1e-3 * R * R * R, 0.073, 0.0);
  EXPECT_NEAR(b.exp_b + b.c, 1.776, 5e-4);
  // kappa of eq. 5 lies in 0.198..0.207 N/m for v in [1e-4, 5e-2] (physics-notes §4).
  for (double v : {1e-4, 1e-3, 1e-2, 5e-2})
    {
      const auto bb = soulie_bridge(R, R, v * R * R * R, 0.073, 0.0);
      const double kappa = capillary_kappa(bb, R, R);
      EXPECT_GT(kappa, 0.197);
      EXPECT_LT(kappa, 0.208);
    }
}

TEST(PairLaws, CundallStrackSaturatesAtCoulomb)
{
  const double kt = 2e3, mu = 0.4, fn = 1e-2;
  const Vec3   n(1, 0, 0), vs(0, 1e-3, 0);
  Vec3 ut = Vec3::Zero(), ft;
  bool slid = false;
  for (int k = 0; k < 100; ++k)
    {
      slid = cundall_strack(kt, mu, fn, n, vs, 1e-4, ut, ft);
      EXPECT_LE(ft.norm(), mu * fn * (1 + 1e-14));
      if (!slid) // elastic branch: f = -k_t * accumulated displacement
        EXPECT_NEAR(ft[1], -kt * 1e-7 * (k + 1), 1e-15);
    }
  EXPECT_TRUE(slid);
  EXPECT_NEAR(ft.norm(), mu * fn, 1e-15);
  EXPECT_LT(ft[1], 0.0); // opposes sliding
  // Unloading from the cap: the spring answers elastically at once.
  const Vec3 back(0, -1e-3, 0);
  const Vec3 f_before = ft;
  EXPECT_FALSE(cundall_strack(kt, mu, fn, n, back, 1e-4, ut, ft));
  EXPECT_NEAR((ft - f_before)[1], kt * 1e-7, 1e-15);
}

TEST(PairLaws, ViscousCoulombSaturates)
{
  const Vec3 vs(0, 0, 2.0);
  const Vec3 f = viscous_coulomb(10.0, 0.4, 1e-2, vs);
  EXPECT_NEAR(f.norm(), 0.4e-2, 1e-16);
  EXPECT_LT(f[2], 0);
  const Vec3 slow = viscous_coulomb(10.0, 0.4, 1e-2, Vec3(0, 0, 1e-5));
  EXPECT_NEAR(slow.norm(), 1e-4, 1e-18); // viscous branch gamma_t |v_s|
  EXPECT_EQ(viscous_coulomb(10.0, 0.4, 1e-2, Vec3::Zero()).norm(), 0.0);
}
