// Elastoplastic boundary problems against closed-form limit loads, and the quadratic convergence
// of Newton with the consistent tangent.
#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <iostream>

#include "fem/boundary_problems.h"
#include "fem/materials.h"
#include "tests/fem/fem_test_main.h"

using namespace meniscus::fem;
using dealii::Point;

namespace
{
MaterialFactory<2> drucker_prager(const DruckerPragerParameters &p)
{
  return [p](const Point<2> &) { return std::make_unique<DruckerPragerMaterial>(p); };
}

OutputSettings quiet()
{
  OutputSettings o;
  o.verbose = false;
  return o;
}

DruckerPragerParameters tresca(double c)
{
  DruckerPragerParameters p;
  p.youngs_modulus = 1e7;
  p.poissons_ratio = 0.3;
  p.cohesion       = c;
  p.friction_angle = 0;
  p.matching       = ConeMatching::plane_strain; // sqrt(J2) <= c: Tresca at plane-strain collapse
  return p;
}

/// Smooth rigid strip footing, B = 2 m, on a weightless Tresca layer 4 m deep, 6 m half-width,
/// Q2, 8 cells under the half footing (h = 0.125 m) graded by 1.25 outwards.
FootingParameters prandtl_footing()
{
  FootingParameters f;
  f.footing_width       = 2;
  f.domain_half_width   = 6;
  f.depth               = 4;
  f.cells_under_footing = 4;
  f.grading             = 1.25;
  f.refinements         = 1;
  f.final_settlement    = 0.1; // ~10 times the elastic settlement at the limit load
  f.density             = 0;
  return f;
}
} // namespace

TEST(StripFooting, PrandtlLimitPressureOnTrescaLayer)
{
  const double      c = 1e4;
  FootingParameters f = prandtl_footing();
  LoadStepping      s;
  s.initial_step = 0.05;
  s.maximum_step = 0.05;
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, strip_footing(f, drucker_prager(tresca(c))), {2, 2}, {}, s, {}, quiet());
  double                q_max = 0;
  problem.on_step = [&](double t) { q_max = std::max(q_max, footing_history_row(problem, f, t)[2]); };
  const auto result = problem.run();
  ASSERT_TRUE(result.completed) << result.stop_reason;
  const double ratio = q_max / ((2 + M_PI) * c);
  std::cout << "footing: q_max = " << q_max << " Pa, q_max / ((2 + pi) c) = " << ratio << ", "
            << problem.n_dofs() << " dofs, " << result.steps << " steps, " << result.newton_iterations
            << " Newton iterations\n";
  // Displacement-driven FE limit loads approach the exact value from above (the discrete
  // mechanism is stiffer). Measured on this mesh: 1.010 with Q2 and 2x2 Gauss points (used here),
  // 1.043 with full 3x3 integration (volumetric locking of the incompressible plastic flow).
  // The 3 % bound fails for a wrong cohesion scaling (xi), a wrong reaction or a locking element.
  EXPECT_GT(ratio, 0.99);
  EXPECT_LT(ratio, 1.03);
}

TEST(VerticalCut, CriticalHeightWithinLimitAnalysisBounds)
{
  // H = 10 m, gamma = rho g = 19620 N/m^3, c chosen so that t = 1 is gamma H / c = 2 (lower bound);
  // gravity is increased until no equilibrium is found.
  VerticalCutParameters v;
  v.height = 10, v.length = 20, v.cells_high = 8, v.cells_long = 16, v.refinements = 1;
  v.density = 2000, v.gravity = 9.81, v.maximum_factor = 2.5;
  const double   c = v.density * v.gravity * v.height / 2;
  LoadStepping   s;
  s.initial_step = 0.25, s.maximum_step = 0.25, s.minimum_step = 2e-3;
  NewtonSettings n;
  n.max_iterations = 15;
  auto p     = tresca(c);
  p.youngs_modulus = 1e9;
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, vertical_cut(v, drucker_prager(p)), {2, 2}, n, s, {}, quiet());
  bool hook_called = false;
  problem.checkpoint_hook = [&](double) { hook_called = true; };
  const auto   result = problem.run();
  const double N      = v.density * v.gravity * result.final_time * v.height / c;
  std::cout << "vertical cut: collapse at gamma H / c = " << N << " (bounds 2 ... 3.83), " << result.steps
            << " steps, " << result.cutbacks << " cut-backs; " << result.stop_reason << '\n';
  EXPECT_FALSE(result.completed);
  EXPECT_TRUE(hook_called);
  // Lower bound 2 (Drucker 1953 stress field), upper bound 3.83 (log-spiral mechanism, Chen
  // 1975); the last converged load can only be below the true limit by one minimum step
  // (2e-3 * 2 in gamma H / c). Measured: 3.81 with Q2 and 2x2 Gauss points on 32 x 16 cells;
  // full integration locks and gives 3.91 there (4.06 on 16 x 8), above the upper bound.
  EXPECT_GT(N, 2.0);
  EXPECT_LT(N, 3.83);
}

namespace
{
/// Residual sequence of one step deep into plastic flow under the footing (frictional,
/// associated Drucker-Prager with hardening), and the largest convergence-order estimate
/// log(r_{k+1}/r_k) / log(r_k/r_{k-1}) before the round-off floor.
std::pair<std::vector<double>, double> newton_residuals(NewtonSettings::Tangent tangent)
{
  FootingParameters f = prandtl_footing();
  f.refinements       = 0;
  DruckerPragerParameters p = tresca(1e4);
  p.friction_angle = p.dilatancy_angle = 20 * M_PI / 180;
  p.hardening_modulus                  = 1e5;
  NewtonSettings n;
  n.relative_tolerance = 1e-13;
  n.absolute_tolerance = 0;
  n.line_search        = false;
  n.tangent            = tangent;
  n.max_iterations     = 200;
  LoadStepping s;
  s.initial_step = s.maximum_step = 1.04; // t = 1.04: settlement 4 mm, beyond first yield
  auto bvp       = strip_footing(f, drucker_prager(p));
  bvp.end_time   = 1.04;
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, bvp, 2, n, s, {}, quiet());
  EXPECT_TRUE(problem.run().completed);
  const auto r    = problem.residual_history().back();
  double     best = 0;
  for (std::size_t k = 1; k + 1 < r.size(); ++k)
    if (r[k + 1] > 1e-12 * r[0])
      best = std::max(best, std::log(r[k + 1] / r[k]) / std::log(r[k] / r[k - 1]));
  return {r, best};
}
} // namespace

TEST(Newton, ModifiedNewtonIsOnlyLinearOnTheSameStep)
{
  // Shows the order test below discriminates: the tangent of the first iteration kept for the
  // whole step converges linearly (order ~1).
  const auto [r, order] = newton_residuals(NewtonSettings::Tangent::step_initial);
  std::cout << "modified Newton: " << r.size() << " iterations, largest order estimate " << order << '\n';
  EXPECT_LT(order, 1.3);
  EXPECT_GT(r.size(), 6u);
}

TEST(Newton, ConsistentTangentConvergesQuadraticallyOnTheSameStep)
{
  const auto [r, order] = newton_residuals(NewtonSettings::Tangent::consistent);
  std::cout << "Newton residuals [N/m]:";
  for (const double x : r)
    std::cout << ' ' << x;
  std::cout << "\nlargest convergence order estimate " << order << '\n';
  ASSERT_GE(r.size(), 3u);
  // Quadratic: the order estimate -> 2 over the last iterations before the round-off floor. A
  // tangent that misses a term converges linearly (~1, as the modified Newton above).
  EXPECT_GT(order, 1.7);
}

TEST(Checkpoint, RestartContinuesExactly)
{
  // Elastoplastic footing with gravity (activation offsets matter): run to t = 1.5, checkpoint,
  // restore into a fresh problem, finish; compare with the uninterrupted run. Same operations in
  // the same order, so the answers agree to round-off (1e-12 relative leaves room for nothing
  // else; a state not restored gives O(1e-2) differences).
  FootingParameters f = prandtl_footing();
  f.refinements = 0, f.density = 1800, f.final_settlement = 0.02;
  DruckerPragerParameters p = tresca(1e4);
  p.friction_angle = p.dilatancy_angle = 20 * M_PI / 180;
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.25, s.growth_factor = 1;
  const std::string stem = "fem_checkpoint_test_" + std::to_string(::getpid());
  auto make = [&](double end) {
    auto bvp     = strip_footing(f, drucker_prager(p));
    bvp.end_time = end;
    return bvp;
  };
  QuasiStaticProblem<2> straight(MPI_COMM_WORLD, make(2.0), 2, {}, s, {}, quiet());
  ASSERT_TRUE(straight.run().completed);
  {
    QuasiStaticProblem<2> first(MPI_COMM_WORLD, make(1.5), 2, {}, s, {}, quiet());
    ASSERT_TRUE(first.run().completed);
    first.save_checkpoint(stem);
  }
  QuasiStaticProblem<2> second(MPI_COMM_WORLD, make(2.0), 2, {}, s, {}, quiet());
  second.load_checkpoint(stem);
  EXPECT_EQ(second.time(), 1.5);
  ASSERT_TRUE(second.run().completed);
  std::remove((stem + ".0.checkpoint").c_str());
  const double a = footing_history_row(straight, f, 2)[2], b = footing_history_row(second, f, 2)[2];
  std::cout << "footing pressure straight " << a << " Pa, restarted " << b << " Pa\n";
  EXPECT_GT(a, 1e4);
  EXPECT_NEAR(b / a, 1.0, 1e-12);
  EXPECT_NEAR(second.displacement_l2_norm() / straight.displacement_l2_norm(), 1.0, 1e-12);
}
