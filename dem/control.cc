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

void check_relax_criterion(const RelaxCriterion &c)
{
  if (!(c.window >= 1) || c.check_interval < 0 || (c.check_interval > 0 && c.window % c.check_interval != 0))
    throw InputError("relax check interval = " + std::to_string(c.check_interval) + " with relax window = " +
                     std::to_string(c.window) + " is not allowed: the window must be a positive number of "
                     "steps and the check interval 0 (once per window) or a divisor of the window");
}

RelaxMonitor::RelaxMonitor(const RelaxCriterion &criterion, const Mat3 &stress_at_start)
  : criterion_(criterion), interval_(criterion.check_interval > 0 ? criterion.check_interval : criterion.window)
{
  check_relax_criterion(criterion);
  ring_.assign(static_cast<std::size_t>(criterion.window / interval_), stress_at_start);
}

bool RelaxMonitor::sample(const Mat3 &stress, double unbalanced_force_ratio)
{
  steps_ += interval_;
  // ring_[next_] is the sample one window before this one (the start until a window has passed)
  const Mat3 before = ring_[next_];
  ring_[next_]      = stress;
  next_             = (next_ + 1) % ring_.size();
  if (steps_ < criterion_.window)
    return false;
  const double scale  = std::max(std::abs(mean_pressure(stress)), criterion_.p_floor);
  const double change = (stress - before).cwiseAbs().maxCoeff();
  return std::abs(unbalanced_force_ratio) <= criterion_.ufr_tolerance && change <= criterion_.stress_tolerance * scale;
}
} // namespace meniscus::dem
