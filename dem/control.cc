#include "dem/control.h"

#include <algorithm>
#include <cmath>

namespace meniscus::dem
{
void apply_control(PeriodicCell &cell, const Control &c)
{
  Mat3 L = c.L;
  if (c.any_stress_driven())
    {
      const Mat3 s = cell.stress();
      const auto &E = cell.contact_stiffness();
      for (int a = 0; a < 6; ++a)
        {
          if (!c.stress_driven[a])
            continue;
          const int    i   = voigt_i[a], j = voigt_j[a];
          const double err = c.target_stress[a] - s(i, j);
          const double e_a = (a < 3 ? 1.0 : 2.0) * E[a];
          double rate = e_a > 0.0 ? c.gain * err / (e_a * cell.dt)
                                  : (err > 0 ? c.max_rate : (err < 0 ? -c.max_rate : 0.0));
          rate = std::clamp(rate, -c.max_rate, c.max_rate);
          if (i == j)
            L(i, i) = rate;
          else
            {
              const double spin = 0.5 * (c.L(i, j) - c.L(j, i));
              L(i, j) = rate + spin;
              L(j, i) = rate - spin;
            }
        }
    }
  cell.L = L;
}

double deviatoric_stress(const Mat3 &s)
{
  const Mat3 dev = s - s.trace() / 3.0 * Mat3::Identity();
  return std::sqrt(1.5 * dev.squaredNorm());
}

double inertial_number(const PeriodicCell &cell, double mean_diameter)
{
  const Mat3   D    = 0.5 * (cell.L + cell.L.transpose());
  const double rate = std::sqrt(2.0 * D.squaredNorm());
  const double p    = std::max(std::abs(mean_pressure(cell.stress())), 1e-12);
  return rate * mean_diameter * std::sqrt(cell.material.density / p);
}
} // namespace meniscus::dem
