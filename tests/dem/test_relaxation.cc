// The relaxation criterion (dem::RelaxCriterion, dem::RelaxMonitor): the stress change over a
// whole window, tested once per window or more often, never before one window has passed.
#include <gtest/gtest.h>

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
