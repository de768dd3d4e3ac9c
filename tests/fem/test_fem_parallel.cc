// Rank independence: the same elastoplastic footing on the communicator of the run (1 or 2 ranks,
// CG + AMG) and on each rank alone (direct solver). The answers differ by solver tolerance only.
// A material update that fails on one rank cuts the step back on all of them. A cost-weighted
// repartition moves cells with their plastic states and leaves the answer unchanged.
#include <deal.II/base/mpi.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>

#include "fem/boundary_problems.h"
#include "fem/materials.h"
#include "tests/fem/elastic_biaxial.h"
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

namespace
{
/// Linear elasticity that cannot represent a strain increment beyond `limit` (as a DEM cell
/// squeezed thinner than its grains): its update then throws TrialStateError. Created so on the
/// last rank only, so that on two ranks one rank fails while the other assembles normally.
class FragileElastic : public LinearElasticMaterial
{
public:
  FragileElastic(double E, double nu, double limit)
    : LinearElasticMaterial(E, nu)
    , limit_(limit)
  {}
  MaterialResponse update(const Tensor<2, 3> &H) override
  {
    double largest = 0;
    for (unsigned int i = 0; i < 3; ++i)
      for (unsigned int j = 0; j < 3; ++j)
        largest = std::max(largest, std::abs(0.5 * (H[i][j] + H[j][i])));
    if (largest > limit_)
      throw TrialStateError("strain increment " + std::to_string(largest) + " beyond " + std::to_string(limit_));
    return LinearElasticMaterial::update(H);
  }
  std::unique_ptr<MaterialPoint> clone() const override { return std::make_unique<FragileElastic>(*this); }

private:
  double limit_;
};
} // namespace

/// A material update that fails is a failed iterate, on every rank alike: the step is cut back
/// and the run ends where the uninterrupted elastic one does (no deadlock when only one rank
/// fails, no committed state lost).
TEST(Parallel, AFailedMaterialUpdateCutsTheStepBackOnEveryRank)
{
  const double E = 1e7, nu = 0.3;
  CompressionTestParameters p;
  p.cells_across = 4, p.cells_high = 8, p.refinements = 0, p.final_axial_strain = 0.01;
  p.confining_pressure = 1e4; // confinement strains ~5e-4: below the limit in any step
  const bool fragile_here = dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) ==
                            dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) - 1;
  // Compression steps of 0.5 impose 5e-3 of axial strain, beyond the limit 4e-3; steps of 0.25
  // (one cut-back) impose 2.5e-3.
  const auto material = [&](const dealii::Point<2> &) -> std::unique_ptr<MaterialPoint> {
    if (fragile_here)
      return std::make_unique<FragileElastic>(E, nu, 4e-3);
    return std::make_unique<LinearElasticMaterial>(E, nu);
  };
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.5;
  s.minimum_step = 0.1;
  NewtonSettings n;
  n.relative_tolerance = 1e-11;
  n.absolute_tolerance = 1e-12;
  OutputSettings o;
  o.verbose = false;
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, compression_test<2>(p, material), 2, n, s, {}, o);
  std::vector<double> last_row;
  problem.on_step = [&](double t) { last_row = compression_history_row(problem, p, problem.load_time(t)); };
  const auto r = problem.run();
  ASSERT_TRUE(r.completed);
  // The first compression step fails and is cut back to 0.25; the grown steps after it (0.375)
  // stay below the limit. Every cut-back is such a failure.
  EXPECT_GE(r.failed_material_updates, 1u);
  EXPECT_EQ(r.cutbacks, r.failed_material_updates);
  // The end state against the closed form of the elastic plane-strain biaxial (compression
  // positive in the history row): converged to 1e-11, whatever path of steps it took.
  const double loaded = closed_form::elastic_biaxial_axial_stress(E, nu, p.confining_pressure, p.final_axial_strain);
  ASSERT_FALSE(last_row.empty());
  EXPECT_NEAR(last_row[2], loaded, 1e-8 * loaded);
}

namespace
{
/// Drucker-Prager whose load-balancing cost is set by where it sits, as a DEM cell's cost is set by
/// its physics (a wet or failing cell runs more work): a contrast of costs that the partition by
/// cell counts ignores.
class CostlyDruckerPrager : public DruckerPragerMaterial
{
public:
  CostlyDruckerPrager(const DruckerPragerParameters &p, double cost)
    : DruckerPragerMaterial(p)
    , cost_(cost)
  {}
  double                         cost() const override { return cost_; }
  std::unique_ptr<MaterialPoint> clone() const override { return std::make_unique<CostlyDruckerPrager>(*this); }

private:
  double cost_;
};

struct BalancedAnswer
{
  std::vector<double> pressures;
  double              norm = 0;
  unsigned int        moves = 0; ///< balance checks after which this rank owned another number of cells
  std::vector<QuasiStaticProblem<2>::BalanceRecord> log;
};

/// The elastoplastic footing of solve(), its points under the footing (x < 1 m) 20 times as costly
/// as the rest; with `balance`, a cost-weighted repartition after every converged step.
BalancedAnswer solve_costly_footing(bool balance)
{
  FootingParameters f;
  f.footing_width = 2, f.domain_half_width = 6, f.depth = 4, f.cells_under_footing = 4, f.refinements = 0;
  f.final_settlement = 0.02;
  DruckerPragerParameters p;
  p.youngs_modulus = 2e7, p.cohesion = 1e4, p.friction_angle = p.dilatancy_angle = 25 * M_PI / 180;
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.25;
  LinearSolverSettings ls;
  ls.type               = LinearSolverSettings::Type::cg_amg;
  ls.relative_tolerance = 1e-12;
  NewtonSettings n;
  n.relative_tolerance = 1e-10;
  OutputSettings o;
  o.verbose = false;
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, strip_footing(f, [p](const dealii::Point<2> &x) {
                                  return std::make_unique<CostlyDruckerPrager>(p, x[0] < 1 ? 20.0 : 1.0);
                                }), 2, n, s, ls, o);
  BalancedAnswer a;
  problem.on_step = [&](double t) {
    a.pressures.push_back(footing_history_row(problem, f, t)[2]);
    if (balance)
      {
        const auto owned = problem.triangulation().n_locally_owned_active_cells();
        problem.balance_load(1.0);
        a.moves += problem.triangulation().n_locally_owned_active_cells() != owned;
      }
  };
  EXPECT_TRUE(problem.run().completed);
  a.norm = problem.displacement_l2_norm();
  a.log  = problem.balance_log();
  return a;
}
} // namespace

/// Repartitioning by measured costs moves cells, and every point's plastic history with its cell:
/// the balanced run answers as the unbalanced one. A history lost or mixed up in the migration
/// (state reset, states of another cell) changes the footing's plastic response by O(1).
TEST(Parallel, CostWeightedRepartitionMovesCellsWithTheirPlasticStates)
{
  if (dealii::Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD) < 2)
    GTEST_SKIP() << "repartitioning needs two ranks (fem_parallel_2_ranks)";
  const BalancedAnswer fixed    = solve_costly_footing(false);
  const BalancedAnswer balanced = solve_costly_footing(true);
  ASSERT_EQ(balanced.log.size(), balanced.pressures.size()); // a check after every step
  // The first check sees the count partition, the costly points all on one side of the cut.
  ASSERT_FALSE(balanced.log.empty());
  EXPECT_GT(balanced.log.front().imbalance_before, 1.3);
  for (const auto &r : balanced.log)
    EXPECT_LE(r.imbalance_after, r.imbalance_before * (1 + 1e-12));
  EXPECT_LT(balanced.log.front().imbalance_after, 0.8 * balanced.log.front().imbalance_before);
  // Later checks keep the weighted partition: the costs do not change.
  EXPECT_LT(balanced.log.back().imbalance_before, 0.8 * balanced.log.front().imbalance_before);
  EXPECT_GE(dealii::Utilities::MPI::max(balanced.moves, MPI_COMM_WORLD), 1u);
  ASSERT_EQ(fixed.pressures.size(), balanced.pressures.size());
  double max_diff = 0, max_p = 0;
  for (std::size_t k = 0; k < fixed.pressures.size(); ++k)
    {
      max_diff = std::max(max_diff, std::abs(balanced.pressures[k] - fixed.pressures[k]));
      max_p    = std::max(max_p, std::abs(fixed.pressures[k]));
    }
  ASSERT_GT(max_p, 1e4);
  if (dealii::Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0)
    std::cout << "imbalance " << balanced.log.front().imbalance_before << " -> "
              << balanced.log.front().imbalance_after << " at the first check, "
              << balanced.log.back().imbalance_before << " at the last; footing pressure max relative "
              << "difference balanced vs fixed partition " << max_diff / max_p << '\n';
  // Same tolerance as SameAnswerOnOneAndSeveralRanks: the new partition sums the assembly in
  // another order, a round-off difference that Newton (1e-10) and CG (1e-12) bound.
  EXPECT_LT(max_diff / max_p, 1e-7);
  EXPECT_LT(std::abs(balanced.norm / fixed.norm - 1), 1e-7);
}
