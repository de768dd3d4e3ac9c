// Helpers shared by the DEM tests.
#pragma once

#include <map>
#include <utility>

#include "dem/program.h"

namespace meniscus::dem::testing
{
/// Every pair (i < j, any periodic image) closer than R_i + R_j + extra, found by brute force
/// over image shifts n in [-K, K]^3 of the lattice basis h (any basis of the cell's lattice
/// will do if K is large enough), as (i, j) -> branch vectors x_j + h n - x_i.
inline std::multimap<std::pair<int, int>, Vec3> brute_force_pairs(const PeriodicCell &c, const Mat3 &h, int K,
                                                                 double extra)
{
  std::multimap<std::pair<int, int>, Vec3> out;
  const auto &g = c.grains;
  for (std::size_t i = 0; i < g.size(); ++i)
    for (std::size_t j = i + 1; j < g.size(); ++j)
      for (int a = -K; a <= K; ++a)
        for (int b = -K; b <= K; ++b)
          for (int d = -K; d <= K; ++d)
            {
              const Vec3   l   = g.x[j] + h * Vec3(a, b, d) - g.x[i];
              const double lim = g.r[i] + g.r[j] + extra;
              if (l.squaredNorm() < lim * lim)
                out.emplace(std::make_pair(int(i), int(j)), l);
            }
  return out;
}

/// Two (or more) grains in a large periodic box: the box is far bigger than the interaction
/// range, so only the pair under test interacts.
inline PeriodicCell box_with(const std::vector<std::pair<Vec3, double>> &grains, double side = 0.02,
                             double dt_factor = 0.02)
{
  PeriodicCell c;
  c.h = side * Mat3::Identity();
  for (const auto &[x, r] : grains)
    c.grains.add(x, r, c.material.density);
  c.set_time_step_factor(dt_factor);
  return c;
}

/// A small jammed, frictional packing at p = 1 kPa, prepared once per test program (the
/// preparation is itself tested in test_packing.cc).
inline const PeriodicCell &loaded_packing()
{
  static PeriodicCell cell = [] {
    PeriodicCell c;
    PrepareSpec  spec;
    spec.n_grains        = 150;
    spec.seed            = 7;
    spec.target_pressure = 1000.0;
    RelaxCriterion relax;
    relax.ufr_tolerance = 0.02;
    run_preparation(c, spec, 0.7, relax);
    c.L.setZero();
    c.run(1);
    return c;
  }();
  return cell;
}
} // namespace meniscus::dem::testing
