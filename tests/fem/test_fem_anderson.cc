// Anderson acceleration (fem/anderson.h) on linear fixed-point problems, where its behaviour is
// known in closed form: on x <- x + P (b - A x) with memory >= n it is equivalent to GMRES on the
// preconditioned system and reaches the solution in at most n + 1 updates.
#include <gtest/gtest.h>

#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/vector.h>

#include <cmath>

#include "fem/anderson.h"

using meniscus::fem::AndersonMixer;
using Vec = dealii::Vector<double>;

namespace
{
// A 6x6 SPD matrix with eigenvalues spread over [1, 40] and the right-hand side b.
struct Problem
{
  dealii::FullMatrix<double> A;
  Vec                        b;
  Problem()
    : A(6, 6), b(6) // not braces: Vector has an initializer-list constructor
  {
    for (unsigned int i = 0; i < 6; ++i)
      {
        A(i, i) = 1.0 + 39.0 * i / 5.0 + 2.0;
        b(i)    = std::sin(1.0 + i);
        if (i > 0)
          A(i, i - 1) = A(i - 1, i) = -1.0;
      }
  }
  /// The plain update of a too stiff tangent: f = (b - A x) / 50 (Richardson, like a Newton
  /// step whose tangent is 50 / lambda times too stiff).
  Vec update(const Vec &x) const
  {
    Vec r(6);
    A.vmult(r, x);
    r.sadd(-1.0, 1.0, b); // b - A x
    r /= 50.0;
    return r;
  }
  double residual(const Vec &x) const
  {
    Vec r(6);
    A.vmult(r, x);
    r -= b;
    return r.l2_norm() / b.l2_norm();
  }
};

int iterations_to(const Problem &p, unsigned int memory, double tol, int max_it)
{
  AndersonMixer<Vec> mixer(memory, 1e9); // no step-length guard: the algorithm alone
  Vec x(6);
  for (int it = 0; it < max_it; ++it)
    {
      if (p.residual(x) <= tol)
        return it;
      Vec f = p.update(x);
      mixer.accelerate(x, f);
      x += f;
    }
  return max_it;
}
} // namespace

TEST(Anderson, OffIsThePlainIteration)
{
  const Problem p;
  AndersonMixer<Vec> mixer(0);
  Vec x(6), f = p.update(x), g = f;
  EXPECT_FALSE(mixer.accelerate(x, f));
  for (unsigned int i = 0; i < 6; ++i)
    EXPECT_EQ(f(i), g(i));
}

double residual_after(const Problem &p, unsigned int memory, int updates)
{
  AndersonMixer<Vec> mixer(memory, 1e9); // no step-length guard: the algorithm alone
  Vec x(6);
  for (int it = 0; it < updates; ++it)
    {
      Vec f = p.update(x);
      mixer.accelerate(x, f);
      x += f;
    }
  return p.residual(x);
}

TEST(Anderson, FullMemoryConvergesLikeGmresInAtMostNPlusOneUpdates)
{
  const Problem p;
  // The plain iteration contracts by about 1 - lambda_min / 50 per step: hundreds of steps.
  EXPECT_GT(iterations_to(p, 0, 1e-8, 2000), 250);
  // n = 6 unknowns: in exact arithmetic the solution after n + 1 = 7 updates (Walker and Ni:
  // x_{k+1} = g(x_k^GMRES)); here up to round-off and the 1e-10 relative shift of the
  // least-squares problem; the plain iteration has not even gained one digit by then.
  EXPECT_LT(residual_after(p, 6, 7), 1e-6);
  EXPECT_GT(residual_after(p, 0, 7), 0.1);
}

TEST(Anderson, ShortMemoryStillAccelerates)
{
  const Problem p;
  const int plain = iterations_to(p, 0, 1e-8, 5000);
  const int m2    = iterations_to(p, 2, 1e-8, 5000);
  EXPECT_LT(m2, plain / 2);
}

TEST(Anderson, ResetForgetsTheHistory)
{
  const Problem p;
  AndersonMixer<Vec> mixer(3);
  Vec x(6);
  for (int it = 0; it < 3; ++it)
    {
      Vec f = p.update(x);
      mixer.accelerate(x, f);
      x += f;
    }
  EXPECT_GT(mixer.history_size(), 0u);
  mixer.reset();
  EXPECT_EQ(mixer.history_size(), 0u);
  Vec f = p.update(x), g = f;
  EXPECT_FALSE(mixer.accelerate(x, f)); // the first call after a reset has nothing to extrapolate
  for (unsigned int i = 0; i < 6; ++i)
    EXPECT_EQ(f(i), g(i));
}
