// A periodic cell doubled along a lattice vector is the same infinite packing: its stress, its
// network stiffness and its motion are those of the original; a cell flattened below its
// interaction cut-off is doubled instead of failing, when allowed.
#include <gtest/gtest.h>

#include <cmath>

#include "common.h"
#include "dem/homogenization.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
double cut_off(const PeriodicCell &c)
{
  const double r_max = *std::max_element(c.grains.r.begin(), c.grains.r.end());
  return 2.0 * r_max + c.interaction_range() + c.skin_factor * mean_diameter(c.grains);
}

double smallest_height(const PeriodicCell &c)
{
  return std::min({c.height(0), c.height(1), c.height(2)});
}

/// b: a copy of a whose Verlet skin is so wide that its thinnest lattice height is below the
/// cut-off, so that the next rebuild replicates it (the skin only pads the list: no force
/// depends on it).
PeriodicCell replicated(const PeriodicCell &a, std::size_t max_grains)
{
  PeriodicCell b = a;
  b.max_grains = max_grains;
  const double d_mean = mean_diameter(b.grains);
  const double r_max  = *std::max_element(b.grains.r.begin(), b.grains.r.end());
  b.skin_factor = (1.05 * smallest_height(a) - 2.0 * r_max - a.interaction_range()) / d_mean;
  b.initialize();
  return b;
}

void expect_same_state(const PeriodicCell &a, const PeriodicCell &b, double factor, double tol)
{
  const double s = a.stress().norm();
  ASSERT_GT(s, 100.0);
  EXPECT_LT((a.stress() - b.stress()).norm(), tol * s);
  EXPECT_LT((a.stress_capillary() - b.stress_capillary()).norm(), tol * s);
  EXPECT_EQ(b.n_contacts(), std::llround(factor * a.n_contacts()));
  EXPECT_EQ(b.n_bridges(), std::llround(factor * a.n_bridges()));
  EXPECT_NEAR(b.elastic_energy(), factor * a.elastic_energy(), tol * factor * a.elastic_energy());
  EXPECT_NEAR(b.solid_fraction(), a.solid_fraction(), 1e-12);
  const Mat6 Ca = network_stiffness(a), Cb = network_stiffness(b);
  EXPECT_LT((Ca - Cb).norm(), tol * Ca.norm());
}
} // namespace

TEST(Replication, ADoubledCellIsTheSamePacking)
{
  for (const double w : {0.0, 0.01})
    {
      SCOPED_TRACE("water content " + std::to_string(w));
      PeriodicCell a = loaded_packing();
      a.compute_stiffness = false;
      if (w > 0)
        {
          a.set_water_content(w);
          a.run(200); // contacts and bridges with history: springs loaded, some bridges at a distance
        }
      const std::size_t n = a.grains.size();
      PeriodicCell b = replicated(a, 8 * n);
      const double factor = double(b.grains.size()) / n;
      ASSERT_GE(factor, 2.0);
      // The state right after the doubling: one step of each at rest.
      a.run(1);
      b.run(1);
      // Sums over twice the pairs in another order: round-off only.
      expect_same_state(a, b, factor, 1e-11);
      EXPECT_NEAR(b.water.total, factor * a.water.total, 1e-12 * a.water.total + 1e-30);
      EXPECT_NEAR(b.water_in_bridges() + b.water.free, b.water.total, 1e-9 * b.water.total + 1e-30);
      EXPECT_EQ(b.water.content, a.water.content);
      // Then a shear with stretch: the copies move as their originals, to round-off that the
      // packing's chaos amplifies over the run (bounded here over 300 steps).
      Mat3 L = Mat3::Zero();
      L(0, 1) = 2e-5 / a.dt / 300;
      L(2, 2) = -1e-5 / a.dt / 300;
      a.L = b.L = L;
      a.run(300);
      b.run(300);
      expect_same_state(a, b, factor, 1e-7);
    }
}

TEST(Replication, AFlattenedCellIsDoubledInsteadOfFailing)
{
  PeriodicCell base = loaded_packing();
  base.compute_stiffness = false;
  base.set_water_content(0.005);
  const std::size_t n = base.grains.size();
  ASSERT_GT(smallest_height(base), 1.5 * cut_off(base));
  ASSERT_LT(std::exp(-1.5) * smallest_height(base), cut_off(base));
  // Isochoric flattening along z at a log strain of 1.5 (heights shrink 4.5-fold): the cell
  // follows dh/dt = (H / T) h, so its deformation is exp(H).
  const HomogenizationSettings settings = [] {
    HomogenizationSettings s;
    s.inertial_number     = 1.0;  // fast: this tests the mechanism, not quasi-static answers
    s.max_strain_per_step = 1e-3;
    s.relax.max_steps     = 0;
    return s;
  }();
  const Mat3 H = Vec3(0.75, 0.75, -1.5).asDiagonal();

  PeriodicCell refused = base;
  EXPECT_THROW(apply_increment(refused, H, settings), RunError);

  PeriodicCell doubled = base;
  HomogenizationSettings allowed = settings;
  allowed.max_grains = 64 * n;
  const HomogenizedResponse r = apply_increment(doubled, H, allowed);
  EXPECT_GT(doubled.grains.size(), n);
  EXPECT_EQ(doubled.grains.size() % n, 0u);
  EXPECT_GE(smallest_height(doubled), cut_off(doubled));
  EXPECT_TRUE(r.stress.allFinite());
  // Isochoric, to the step map A = I + L dt + (L dt)^2 / 2 (its error (L dt)^3 / 6 per step sums
  // to ~2e-7 of the volume here); replication itself keeps the solid fraction exactly.
  EXPECT_NEAR(doubled.solid_fraction(), base.solid_fraction(), 1e-6 * base.solid_fraction());
  const double copies = double(doubled.grains.size()) / n;
  EXPECT_NEAR(doubled.water.total, copies * base.water.total, 1e-12 * copies * base.water.total);
  EXPECT_NEAR(doubled.water_in_bridges() + doubled.water.free, doubled.water.total, 1e-9 * doubled.water.total);

  // Too few grains allowed: the same failure as without replication, saying so.
  PeriodicCell capped = base;
  HomogenizationSettings tight = settings;
  tight.max_grains = n; // not even one doubling
  try
    {
      apply_increment(capped, H, tight);
      ADD_FAILURE() << "a cell flattened below its cut-off ran on";
    }
  catch (const RunError &e)
    {
      EXPECT_NE(std::string(e.what()).find("too thin"), std::string::npos) << e.what();
    }
}
