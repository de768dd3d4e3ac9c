// Rank independence: the same elastoplastic footing on the communicator of the run (1 or 2 ranks,
// CG + AMG) and on each rank alone (direct solver). The answers differ by solver tolerance only.
#include <deal.II/base/mpi.h>

#include <cmath>
#include <iostream>

#include "fem/boundary_problems.h"
#include "fem/materials.h"
#include "tests/fem/fem_test_main.h"

using namespace meniscus::fem;

namespace
{
struct Answer
{
  std::vector<double> pressures;
  double              norm = 0, average_xx = 0;
};

Answer solve(MPI_Comm comm, LinearSolverSettings::Type solver_type)
{
  FootingParameters f;
  f.footing_width = 2, f.domain_half_width = 6, f.depth = 4, f.cells_under_footing = 4, f.refinements = 0;
  f.final_settlement = 0.02;
  f.density          = 1800; // with gravity, so the gravity stage and the activation are exercised
  DruckerPragerParameters p;
  p.youngs_modulus = 2e7, p.cohesion = 1e4, p.friction_angle = p.dilatancy_angle = 25 * M_PI / 180;
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.25; // fixed steps: no path-dependent step choice
  LinearSolverSettings ls;
  ls.type               = solver_type;
  ls.relative_tolerance = 1e-12;
  NewtonSettings n;
  n.relative_tolerance = 1e-10;
  OutputSettings o;
  o.verbose = false;
  QuasiStaticProblem<2> problem(
    comm, strip_footing(f, [p](const dealii::Point<2> &) { return std::make_unique<DruckerPragerMaterial>(p); }), 2, n, s, ls, o);
  Answer a;
  problem.on_step = [&](double t) { a.pressures.push_back(footing_history_row(problem, f, t)[2]); };
  EXPECT_TRUE(problem.run().completed);
  a.norm       = problem.displacement_l2_norm();
  a.average_xx = problem.average_stress()[0][0];
  return a;
}
} // namespace

TEST(Parallel, SameAnswerOnOneAndSeveralRanks)
{
  const Answer distributed = solve(MPI_COMM_WORLD, LinearSolverSettings::Type::cg_amg);
  const Answer alone       = solve(MPI_COMM_SELF, LinearSolverSettings::Type::direct);
  ASSERT_EQ(distributed.pressures.size(), alone.pressures.size());
  // Relative to the largest pressure: during the gravity stage the footing is free and its
  // "pressure" is residual noise around zero.
  double max_diff = 0, max_p = 0;
  for (std::size_t k = 0; k < alone.pressures.size(); ++k)
    {
      max_diff = std::max(max_diff, std::abs(distributed.pressures[k] - alone.pressures[k]));
      max_p    = std::max(max_p, std::abs(alone.pressures[k]));
    }
  ASSERT_GT(max_p, 1e4); // the footing was loaded (> 10 kPa)
  const double max_rel = max_diff / max_p;
  const double norm_rel = std::abs(distributed.norm / alone.norm - 1);
  const double xx_rel   = std::abs(distributed.average_xx / alone.average_xx - 1);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::cout << dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD)
              << " rank(s) vs 1: footing pressure max relative difference " << max_rel
              << ", |u| relative difference " << norm_rel << ", mean sigma_xx " << xx_rel << '\n';
  // Newton stops at relative residual 1e-10, CG at 1e-12: differences of 1e-8 or more would mean
  // a rank-dependent assembly (ghost or reaction double counting gives O(1) differences).
  EXPECT_LT(max_rel, 1e-7);
  EXPECT_LT(norm_rel, 1e-7);
  EXPECT_LT(xx_rel, 1e-7);
}
