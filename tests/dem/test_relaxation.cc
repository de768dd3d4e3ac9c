// The relaxation criterion (dem::RelaxCriterion, dem::RelaxMonitor): the stress change over a
// whole window, tested once per window or more often, never before one window has passed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "common.h"
#include "dem/control.h"
#include "dem/homogenization.h"

using namespace meniscus::dem;
using namespace meniscus::dem::testing;

namespace
{
Mat3 iso(double s) { return s * Mat3::Identity(); }

/// A stress sequence sampled every `interval` steps, -p0 (1 + e^(-k/tau)) in every diagonal
/// component (k the step): tension positive, so p = p0 (1 + e^(-k/tau)).
Mat3 decaying(std::int64_t k, double p0, double tau) { return iso(-p0 * (1.0 + std::exp(-double(k) / tau))); }

/// The first step count, a multiple of `interval` and at least `window`, at which the change of
/// decaying() over the trailing window is within tol * p: the criterion written out.
std::int64_t first_stop(std::int64_t window, std::int64_t interval, double p0, double tau, double tol)
{
  for (std::int64_t k = window;; k += interval)
    {
      const double change = std::abs(decaying(k, p0, tau)(0, 0) - decaying(k - window, p0, tau)(0, 0));
      if (change <= tol * std::abs(decaying(k, p0, tau)(0, 0)))
        return k;
    }
}

std::int64_t monitor_stop(const RelaxCriterion &c, double p0, double tau)
{
  RelaxMonitor m(c, decaying(0, p0, tau));
  while (m.running())
    if (m.sample(decaying(m.steps() + m.interval(), p0, tau), 0.0))
      return m.steps();
  return -1;
}
} // namespace

TEST(RelaxMonitor, StopsAtTheFirstTestWhereTheChangeOverAWholeWindowIsSmall)
{
  const double p0 = 1e5, tau = 80.0, tol = 0.02;
  for (const std::int64_t interval : {100, 50, 25, 10, 1})
    {
      RelaxCriterion c{1.0, tol, 1.0, 100, 100000};
      c.check_interval = interval;
      EXPECT_EQ(monitor_stop(c, p0, tau), first_stop(100, interval, p0, tau, tol)) << "interval " << interval;
    }
  // 0 means once per window, and the tests of a finer interval include those of a coarser one
  RelaxCriterion c{1.0, tol, 1.0, 100, 100000};
  EXPECT_EQ(monitor_stop(c, p0, tau), first_stop(100, 100, p0, tau, tol));
  EXPECT_LT(first_stop(100, 10, p0, tau, tol), first_stop(100, 100, p0, tau, tol));
}

TEST(RelaxMonitor, NeverStopsBeforeOneWindowNorOnTheUnbalancedForce)
{
  RelaxCriterion c{0.05, 0.02, 1.0, 100, 1000};
  c.check_interval = 10;
  RelaxMonitor m(c, iso(-1e5));
  for (int k = 0; k < 9; ++k)
    EXPECT_FALSE(m.sample(iso(-1e5), 0.0)) << "after " << m.steps() << " steps";
  EXPECT_FALSE(m.sample(iso(-1e5), 0.06)); // steady, but out of balance
  EXPECT_TRUE(m.sample(iso(-1e5), 0.05));
  EXPECT_EQ(m.steps(), 110);
}

TEST(RelaxMonitor, GivesUpAtTheMaximumSteps)
{
  RelaxCriterion c{0.05, 0.02, 1.0, 100, 250};
  c.check_interval = 50;
  RelaxMonitor m(c, iso(0.0));
  int samples = 0;
  while (m.running())
    EXPECT_FALSE(m.sample(iso(-1e5 * ++samples), 0.0)); // the stress keeps changing
  EXPECT_EQ(samples, 5);
  EXPECT_EQ(m.steps(), 250);
}

TEST(RelaxMonitor, RefusesACheckIntervalThatDoesNotDivideTheWindow)
{
  for (const std::int64_t interval : {30, -1, 200})
    {
      RelaxCriterion c{0.05, 0.02, 1.0, 100, 1000};
      c.check_interval = interval;
      EXPECT_THROW(check_relax_criterion(c), InputError) << interval;
      EXPECT_THROW(RelaxMonitor(c, iso(0.0)), InputError) << interval;
    }
  RelaxCriterion c{0.05, 0.02, 1.0, 0, 1000};
  EXPECT_THROW(check_relax_criterion(c), InputError);
}

// A cell update with a check interval equal to the window is the relaxation loop of before the
// interval existed, written out here: run a window, compare with the stress a window earlier.
TEST(RelaxMonitor, OncePerWindowIsTheWindowLoopBitForBit)
{
  PeriodicCell c = loaded_packing();
  c.material.friction = 0.4;
  HomogenizationSettings s;
  s.inertial_number     = 1e-2;
  s.relax               = RelaxCriterion{0.05, 0.02, 1.0, 50, 5000};
  s.relax_local_damping = 0.2;
  Mat3 H   = Mat3::Zero();
  H(0, 1)  = 2e-3;
  PeriodicCell monitored = c;
  const HomogenizedResponse r = apply_increment(monitored, H, s);
  ASSERT_TRUE(r.relaxed);

  // the increment alone (no relaxation), then the loop
  HomogenizationSettings no_relax = s;
  no_relax.relax.max_steps        = 0;
  PeriodicCell written            = c;
  const HomogenizedResponse inc   = apply_increment(written, H, no_relax);
  written.local_damping           = s.relax_local_damping;
  Mat3         previous           = written.stress();
  std::int64_t relax_steps        = 0;
  for (;;)
    {
      written.run(s.relax.window);
      relax_steps += s.relax.window;
      const Mat3 now = written.stress();
      const bool steady = (now - previous).cwiseAbs().maxCoeff() <= 0.02 * std::abs(mean_pressure(now));
      previous          = now;
      if (steady && std::abs(written.unbalanced_force_ratio()) <= 0.05)
        break;
    }
  EXPECT_EQ(r.relax_steps, relax_steps);
  EXPECT_EQ(r.steps, inc.steps + relax_steps);
  for (std::size_t i = 0; i < c.grains.size(); ++i)
    ASSERT_EQ(monitored.grains.x[i], written.grains.x[i]) << "grain " << i;

  // Tested every 10 steps: it stops no later, at a multiple of 10, and its own last window is
  // steady to the tolerance (the criterion is the same, only tested more often).
  HomogenizationSettings often = s;
  often.relax.check_interval   = 10;
  PeriodicCell fine            = c;
  const HomogenizedResponse f  = apply_increment(fine, H, often);
  ASSERT_TRUE(f.relaxed);
  EXPECT_LE(f.relax_steps, r.relax_steps);
  EXPECT_EQ(f.relax_steps % 10, 0);
  EXPECT_GE(f.relax_steps, 50);
  EXPECT_LE(std::abs(fine.unbalanced_force_ratio()), 0.05);
}

namespace
{
Mat3 rotation_z(double a)
{
  Mat3 R = Mat3::Identity();
  R(0, 0) = R(1, 1) = std::cos(a);
  R(0, 1) = -std::sin(a);
  R(1, 0) = std::sin(a);
  return R;
}
} // namespace

// The two measures of an increment, against what they are by hand: a shear of amount g along a
// band at angle a, H = g t (x) n with t = (cos a, sin a, 0) and n = (-sin a, cos a, 0), whose
// sym(H) has the principal values +-g/2 whatever a, and whose components are g cos a sin a,
// g cos^2 a, g sin^2 a in magnitude.
TEST(IncrementMeasure, PrincipalStrainIsObjectiveAndBlindToRotation)
{
  const double g = 3e-3;
  for (const double a_deg : {0.0, 20.0, 45.0, 60.0, 90.0})
    {
      const double a = a_deg * M_PI / 180.0;
      const Vec3   t(std::cos(a), std::sin(a), 0.0), n(-std::sin(a), std::cos(a), 0.0);
      const Mat3   H = g * t * n.transpose();
      EXPECT_NEAR(increment_size(H, IncrementMeasure::largest_principal_strain), 0.5 * g, 1e-15) << a_deg;
      const double c = std::cos(a), s = std::sin(a);
      EXPECT_NEAR(increment_size(H, IncrementMeasure::largest_component),
                  g * std::max({std::abs(c * s), c * c, s * s}), 1e-15)
        << a_deg;
    }
  // a rigid rotation (to first order: a skew H) has no principal strain; any stretch rotated
  // into another frame keeps its measure
  Mat3 W = Mat3::Zero();
  W(0, 1) = 1e-2;
  W(1, 0) = -1e-2;
  EXPECT_EQ(increment_size(W, IncrementMeasure::largest_principal_strain), 0.0);
  EXPECT_EQ(increment_size(W, IncrementMeasure::largest_component), 1e-2);
  Mat3 E = Mat3::Zero();
  E(0, 0) = -2e-3, E(1, 1) = 1.2e-3, E(2, 2) = 0.4e-3;
  const Mat3 R = rotation_z(0.7);
  EXPECT_NEAR(increment_size(R * E * R.transpose(), IncrementMeasure::largest_principal_strain), 2e-3, 1e-17);
  EXPECT_NEAR(increment_size(E, IncrementMeasure::largest_component), 2e-3, 1e-17);
  EXPECT_LT(increment_size(R * E * R.transpose(), IncrementMeasure::largest_component), 2e-3 * 0.99);
}

// The step count of an update follows the measure: the same shear along the x axis takes half
// the increment steps by its principal strain, and a rotation alone only the minimum.
TEST(IncrementMeasure, SetsTheStepsOfAnUpdate)
{
  const PeriodicCell c = loaded_packing();
  HomogenizationSettings s;
  s.inertial_number     = 1e-2;
  s.max_strain_per_step = 1e-5;
  s.min_steps           = 20;
  s.relax.max_steps     = 0;
  Mat3 H  = Mat3::Zero();
  H(0, 1) = 2e-3;
  PeriodicCell a = c, b = c;
  const auto by_component = apply_increment(a, H, s);
  s.increment_measure     = IncrementMeasure::largest_principal_strain;
  const auto by_principal = apply_increment(b, H, s);
  ASSERT_GT(by_component.steps, 2 * s.min_steps);
  // ceil(x / 2) against ceil(x): equal to (ceil(x) + 1) / 2, give or take one step for the
  // round-off of the eigenvalue when x is a whole number
  EXPECT_NEAR(by_principal.steps, (by_component.steps + 1) / 2, 1);
  Mat3 W  = Mat3::Zero();
  W(0, 1) = 2e-3;
  W(1, 0) = -2e-3;
  PeriodicCell r = c;
  EXPECT_EQ(apply_increment(r, W, s).steps, s.min_steps);
}

// The parameter file names the measure; a name that is not one of the two is refused with the
// parameter, the value and the names allowed (the bvp front end also restricts the entry).
TEST(IncrementMeasure, NamesInParameterFiles)
{
  for (const auto m : {IncrementMeasure::largest_component, IncrementMeasure::largest_principal_strain})
    EXPECT_EQ(increment_measure_from_name(increment_measure_name(m), "increment measure"), m);
  EXPECT_EQ(increment_measure_from_name("largest principal strain", "p"), IncrementMeasure::largest_principal_strain);
  EXPECT_EQ(increment_measure_from_name("largest component", "p"), IncrementMeasure::largest_component);
  try
    {
      increment_measure_from_name("principal", "subsection 'DEM cells': increment measure");
      FAIL() << "an unknown measure was accepted";
    }
  catch (const InputError &e)
    {
      const std::string what = e.what();
      EXPECT_NE(what.find("increment measure = 'principal'"), std::string::npos) << what;
      EXPECT_NE(what.find("'largest component' or 'largest principal strain'"), std::string::npos) << what;
    }
}
