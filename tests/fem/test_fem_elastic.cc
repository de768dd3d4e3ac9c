// Linear elasticity through the whole FEM path: patch test (2D and 3D, distorted cells, Dirichlet
// plus traction boundaries) and convergence rates against a manufactured solution.
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_out.h>
#include <deal.II/grid/grid_tools.h>

#include <filesystem>
#include <map>
#include <fstream>

#include <cmath>
#include <unistd.h>

#include "fem/boundary_problems.h"
#include "fem/materials.h"
#include "fem/quasi_static_problem.h"
#include "tests/fem/elastic_biaxial.h"
#include "tests/fem/fem_test_main.h"

using namespace meniscus::fem;
using dealii::Point;

namespace
{
constexpr double E = 1e7, nu = 0.3;

NewtonSettings tight_newton()
{
  NewtonSettings n;
  n.relative_tolerance = 1e-11;
  n.absolute_tolerance = 1e-12;
  return n;
}

LoadStepping one_step()
{
  LoadStepping s;
  s.initial_step = s.maximum_step = 1.0;
  return s;
}

OutputSettings quiet()
{
  OutputSettings o;
  o.verbose = false;
  return o;
}

/// Linear field u = A x: constant strain, so any mesh of Q1 (or Q2) cells represents it exactly.
template <int dim>
double patch_test()
{
  dealii::Tensor<2, dim> A;
  for (unsigned int i = 0; i < dim; ++i)
    for (unsigned int j = 0; j < dim; ++j)
      A[i][j] = 1e-3 * (1 + i + 2 * j) * (i == j ? -1 : 0.5);
  const auto exact = [A](const Point<dim> &x) { return A * x; };
  // Stress of the 3D-embedded strain (plane strain in 2D).
  dealii::Tensor<2, 3> H;
  for (unsigned int i = 0; i < dim; ++i)
    for (unsigned int j = 0; j < dim; ++j)
      H[i][j] = A[i][j];
  const auto sigma3 = LinearElasticMaterial(E, nu).update(H).stress;

  BoundaryValueProblem<dim> bvp;
  bvp.name      = "patch test";
  bvp.make_mesh = [](dealii::parallel::distributed::Triangulation<dim> &tria) {
    dealii::GridGenerator::subdivided_hyper_cube(tria, 3, 0.0, 1.0, true);
    // Distort interior vertices; the boundary stays the unit cube.
    dealii::GridTools::transform(
      [](const Point<dim> &p) {
        Point<dim> q = p;
        double     bubble = 1;
        for (unsigned int d = 0; d < dim; ++d)
          bubble *= std::sin(M_PI * p[d]);
        for (unsigned int d = 0; d < dim; ++d)
          q[d] += 0.12 * bubble * std::cos(3.0 * p[(d + 1) % dim] + d);
        return q;
      },
      tria);
  };
  bvp.material = [](const Point<dim> &) { return std::make_unique<LinearElasticMaterial>(E, nu); };
  // Dirichlet on the low faces (colorize: 0, 2, 4), exact traction sigma.n on the high ones.
  for (unsigned int d = 0; d < dim; ++d)
    for (unsigned int c = 0; c < dim; ++c)
      bvp.displacements.push_back({dealii::types::boundary_id(2 * d), c,
                                   [exact, c](const Point<dim> &x, double t) { return t * exact(x)[c]; }});
  for (unsigned int d = 0; d < dim; ++d)
    bvp.tractions.push_back({dealii::types::boundary_id(2 * d + 1),
                             [sigma3](const Point<dim> &, const dealii::Tensor<1, dim> &n, double t) {
                               dealii::Tensor<1, dim> tr;
                               for (unsigned int i = 0; i < dim; ++i)
                                 for (unsigned int j = 0; j < dim; ++j)
                                   tr[i] += t * sigma3[i][j] * n[j];
                               return tr;
                             }});
  QuasiStaticProblem<dim> problem(MPI_COMM_WORLD, bvp, 1, tight_newton(), one_step(), {}, quiet());
  const auto              result = problem.run();
  EXPECT_TRUE(result.completed);
  const auto err = problem.displacement_error(exact);
  // Average stress must equal the exact (uniform) stress, out-of-plane component included.
  EXPECT_NEAR((problem.average_stress() - sigma3).norm() / sigma3.norm(), 0.0, 1e-10);
  return err.first / 1e-3;
}

// A displacement of order 1e-3 m solved with residual tolerance 1e-11: round-off is ~1e-13; an
// error in assembly, traction integration or the 2D->3D embedding gives O(1e-4) or more.
TEST(PatchTest, PlaneStrainDistortedQ1IsExact) { EXPECT_LT(patch_test<2>(), 1e-10); }
TEST(PatchTest, ThreeDimensionalDistortedQ1IsExact) { EXPECT_LT(patch_test<3>(), 1e-10); }

/// u = A (phi, phi), phi = sin(pi x) sin(pi y) on the unit square, u = 0 on the boundary; the body
/// force is -div(sigma(u)) = -A pi^2 [-2 mu phi + (lambda + mu)(cos pi x cos pi y - phi)] per component.
std::pair<double, double> manufactured_error(unsigned int degree, unsigned int cells)
{
  const double amplitude = 1e-3;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  const auto   exact = [amplitude](const Point<2> &x) {
    const double phi = amplitude * std::sin(M_PI * x[0]) * std::sin(M_PI * x[1]);
    return dealii::Tensor<1, 2>({phi, phi});
  };
  BoundaryValueProblem<2> bvp;
  bvp.name      = "manufactured solution";
  bvp.make_mesh = [cells](dealii::parallel::distributed::Triangulation<2> &tria) {
    dealii::GridGenerator::subdivided_hyper_cube(tria, cells, 0.0, 1.0);
  };
  bvp.material = [](const Point<2> &) { return std::make_unique<LinearElasticMaterial>(E, nu); };
  for (unsigned int c = 0; c < 2; ++c)
    bvp.displacements.push_back({0, c, [](const Point<2> &, double) { return 0.0; }});
  bvp.body_force = [=](const Point<2> &x, double t) {
    const double phi = std::sin(M_PI * x[0]) * std::sin(M_PI * x[1]);
    const double mix = std::cos(M_PI * x[0]) * std::cos(M_PI * x[1]) - phi;
    const double f   = -t * amplitude * M_PI * M_PI * (-2 * mu * phi + (lambda + mu) * mix);
    return dealii::Tensor<1, 2>({f, f});
  };
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, bvp, degree, tight_newton(), one_step(), {}, quiet());
  EXPECT_TRUE(problem.run().completed);
  return problem.displacement_error(exact);
}

void check_rates(unsigned int degree, const std::vector<unsigned int> &cells, double min_l2_rate, double min_h1_rate)
{
  std::vector<std::pair<double, double>> e;
  for (const auto n : cells)
    e.push_back(manufactured_error(degree, n));
  for (std::size_t k = 1; k < e.size(); ++k)
    {
      const double l2_rate = std::log(e[k - 1].first / e[k].first) / std::log(double(cells[k]) / cells[k - 1]);
      const double h1_rate = std::log(e[k - 1].second / e[k].second) / std::log(double(cells[k]) / cells[k - 1]);
      std::cout << "Q" << degree << " h = 1/" << cells[k] << ": L2 error " << e[k].first << " m (rate " << l2_rate
                << "), H1 error " << e[k].second << " (rate " << h1_rate << ")\n";
      if (k + 1 == e.size())
        {
          EXPECT_GT(l2_rate, min_l2_rate);
          EXPECT_GT(h1_rate, min_h1_rate);
        }
    }
}

// Asymptotic rates are p + 1 in L2 and p in H1; the thresholds leave 0.2 for the pre-asymptotic
// range on these coarse meshes, and fail for a rate one order lower (e.g. a wrong quadrature).
TEST(ManufacturedSolution, Q1RatesAreTwoAndOne) { check_rates(1, {8, 16, 32}, 1.8, 0.9); }
TEST(ManufacturedSolution, Q2RatesAreThreeAndTwo) { check_rates(2, {4, 8, 16}, 2.8, 1.8); }

/// A Gmsh file with the documented boundary tags gives the same biaxial answer as the generated
/// mesh (elastic, so the comparison is exact up to round-off).
TEST(MeshFile, GmshMeshWithBoundaryTagsGivesTheGeneratedAnswer)
{
  CompressionTestParameters p;
  p.cells_across = 2, p.cells_high = 4, p.refinements = 0, p.final_axial_strain = 0.01;
  const auto material = [](const Point<2> &) { return std::make_unique<LinearElasticMaterial>(E, nu); };
  const std::string file = (std::filesystem::temp_directory_path() /
                            ("fem_mesh_" + std::to_string(::getpid()) + ".msh")).string();
  {
    dealii::Triangulation<2> tria;
    // colorize: 0 x-min, 1 x-max, 2 y-min, 3 y-max, the numbering of fem::boundary.
    dealii::GridGenerator::subdivided_hyper_rectangle(tria, {2, 4}, Point<2>(0, 0), Point<2>(p.width / 2, p.height), true);
    dealii::GridOut out;
    out.set_flags(dealii::GridOutFlags::Msh(true, false)); // write boundary faces with their ids
    std::ofstream os(file);
    out.write_msh(tria, os);
  }
  std::vector<double> rows[2];
  for (int k = 0; k < 2; ++k)
    {
      CompressionTestParameters q = p;
      if (k == 1)
        q.mesh_file = file;
      LoadStepping s;
      s.initial_step = s.maximum_step = 0.5;
      QuasiStaticProblem<2> problem(MPI_COMM_WORLD, compression_test<2>(q, material), 1, tight_newton(), s, {}, quiet());
      problem.on_step = [&](double t) { rows[k] = compression_history_row(problem, q, t); };
      EXPECT_TRUE(problem.run().completed);
    }
  std::filesystem::remove(file);
  ASSERT_EQ(rows[0].size(), rows[1].size());
  EXPECT_GT(rows[0][2], 1e5); // axial stress above the confinement: the platen moved
  for (std::size_t c = 0; c < rows[0].size(); ++c)
    EXPECT_NEAR(rows[0][c], rows[1][c], 1e-9 * std::abs(rows[0][2])) << "column " << c;
}

/// A load program that loads and then unloads: the problem's loads are evaluated at the load
/// time s(t), so an elastic biaxial pushed to s = 2 and brought back to s = 1 must be in the
/// confined state again. Closed forms (plane strain, smooth platens, lateral pressure p,
/// Lame lambda, mu): at s = 1 the platen has not moved, eps_yy = 0, so sigma_yy =
/// nu / (1 - nu) sigma_xx (uniaxial strain); at s = 2, eps_yy = -e and
/// eps_xx = (-p - lambda eps_yy) / (lambda + 2 mu), sigma_yy = lambda (eps_xx + eps_yy) + 2 mu eps_yy.
TEST(LoadProgram, AnElasticBiaxialUnloadedToTheConfinedStateIsThere)
{
  CompressionTestParameters p;
  p.cells_across = 2, p.cells_high = 4, p.refinements = 0, p.final_axial_strain = 0.01;
  p.confining_pressure = 1e5;
  const auto material = [](const Point<2> &) { return std::make_unique<LinearElasticMaterial>(E, nu); };
  auto bvp = compression_test<2>(p, material);
  bvp.end_time  = 3.0;
  bvp.load_time   = [](double t) { return t <= 2.0 ? t : 4.0 - t; }; // up to 2, back to 1
  bvp.breakpoints = {2.0};
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.75; // 0.75, 1.5, then 2 (the corner), 2.75, 3
  QuasiStaticProblem<2> problem(MPI_COMM_WORLD, bvp, 1, tight_newton(), s, {}, quiet());
  std::map<double, std::vector<double>> rows; // by pseudo-time
  problem.on_step = [&](double t) { rows[t] = compression_history_row(problem, p, problem.load_time(t)); };
  ASSERT_TRUE(problem.run().completed);
  ASSERT_EQ(rows.count(2.0) + rows.count(3.0), 2u); // the step landed on the corner t = 2
  const double pc       = p.confining_pressure;
  const double confined = nu / (1 - nu) * pc; // compression positive
  const double loaded   = closed_form::elastic_biaxial_axial_stress(E, nu, pc, p.final_axial_strain);
  EXPECT_NEAR(rows[2.0][2], loaded, 1e-8 * loaded);
  EXPECT_NEAR(rows[3.0][2], confined, 1e-8 * loaded);
  EXPECT_NEAR(rows[3.0][1], 0.0, 1e-15); // the prescribed axial strain is back at 0
  // elastic: at t = 2.75 (s = 1.25) the state of s = 1.25 on the way up, by linear interpolation
  // between the confined (s = 1) and loaded (s = 2) states
  ASSERT_EQ(rows.count(2.75), 1u);
  EXPECT_NEAR(rows[2.75][2], confined + 0.25 * (loaded - confined), 1e-8 * loaded);
}

/// Linear elasticity plus a deterministic jitter of the stress, as DEM answers relaxed to a
/// tolerance have: delta * p_ref * sin(1e9 * (a . H)) on the diagonal, a non-smooth function of
/// the increment on any scale Newton resolves. No tangent gets ||r|| below what it puts there.
/// The reported tangent is twice the stiffness by default, as approximate DEM tangents are too
/// stiff: Newton then halves ||r|| per iteration until it meets the floor.
class JitteryElastic : public LinearElasticMaterial
{
public:
  JitteryElastic(double amplitude, double tangent_factor = 2.0)
    : LinearElasticMaterial(E, nu)
    , amplitude_(amplitude)
    , tangent_factor_(tangent_factor)
  {}
  MaterialResponse update(const Tensor<2, 3> &H) override
  {
    MaterialResponse r = LinearElasticMaterial::update(H);
    const double     j = amplitude_ * std::sin(1e9 * (H[0][0] + 1.7 * H[1][1] + 2.3 * H[0][1]));
    for (unsigned int i = 0; i < 3; ++i)
      r.stress[i][i] += j;
    r.tangent *= tangent_factor_;
    return r;
  }
  std::unique_ptr<MaterialPoint> clone() const override { return std::make_unique<JitteryElastic>(*this); }

private:
  double amplitude_, tangent_factor_;
};

/// The biaxial of the noise-floor tests: 2 x 4 elements, 1e-2 of axial strain at 100 kPa, and the
/// jitter of its material [Pa]: 3e-3 of p; the floor it makes: up to 6.0e-3 of ||f_int|| (measured).
constexpr double noise_jitter = 300.0;
CompressionTestParameters noisy_biaxial()
{
  CompressionTestParameters p;
  p.cells_across = 2, p.cells_high = 4, p.refinements = 0, p.final_axial_strain = 0.01;
  p.confining_pressure = 1e5;
  return p;
}

/// Newton on a noisy material: with a tolerance under the noise floor it cannot converge; with
/// the stagnation tolerance above it, every step is accepted at the floor and the answer is the
/// closed-form elastic biaxial within what the accepted imbalance allows.
TEST(NoiseFloor, StagnatedStepsAreAcceptedUnderTheBoundAndOnlyThere)
{
  const CompressionTestParameters p      = noisy_biaxial();
  const double                    jitter = noise_jitter;
  const auto material = [jitter](const Point<2> &) { return std::make_unique<JitteryElastic>(jitter); };
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.5;
  s.minimum_step = 0.1;
  NewtonSettings n;
  n.relative_tolerance = 1e-6;
  n.absolute_tolerance = 1e-9;
  {
    QuasiStaticProblem<2> strict(MPI_COMM_WORLD, compression_test<2>(p, material), 2, n, s, {}, quiet());
    const auto r = strict.run();
    EXPECT_FALSE(r.completed); // the floor is real: no step below it
    EXPECT_EQ(r.steps_accepted_at_stagnation, 0u);
  }
  n.stagnation_tolerance = 1e-2;
  QuasiStaticProblem<2> tolerant(MPI_COMM_WORLD, compression_test<2>(p, material), 2, n, s, {}, quiet());
  std::map<double, std::vector<double>> rows;
  tolerant.on_step = [&](double t) { rows[t] = compression_history_row(tolerant, p, tolerant.load_time(t)); };
  const auto r = tolerant.run();
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(r.cutbacks, 0u);
  EXPECT_EQ(r.steps_accepted_at_stagnation, r.steps); // none met 1e-6 ...
  EXPECT_LE(r.largest_accepted_residual, 1e-2);       // ... each was accepted under the bound
  EXPECT_GT(r.largest_accepted_residual, 1e-6);
  // ... and only once Newton had stagnated: the accepting iteration gained less than 10 %
  // (before the floor, each iteration halves ||r||).
  for (const auto &h : tolerant.residual_history())
    {
      ASSERT_GE(h.size(), 2u);
      EXPECT_GT(h.back(), 0.9 * h[h.size() - 2]);
    }
  // The end state (t = 2: axial strain e) against the closed form of the elastic biaxial. The
  // accepted imbalance is at most 1e-2 of ||f_int|| and the jitter 3e-3 of p: the axial stress
  // is off by their sum at most.
  const double pc     = p.confining_pressure;
  const double loaded = closed_form::elastic_biaxial_axial_stress(E, nu, pc, p.final_axial_strain);
  ASSERT_EQ(rows.count(2.0), 1u);
  EXPECT_NEAR(rows[2.0][2], loaded, (1e-2 + jitter / pc) * loaded);

  // A larger stagnation gain stops earlier: at 0.6, an iteration that does not cut ||r|| by
  // more than 60 % stagnates (here already the halving ones before the floor), and is accepted
  // under the same bound: fewer iterations, the same bound on the answer.
  n.stagnation_gain = 0.6;
  QuasiStaticProblem<2> eager(MPI_COMM_WORLD, compression_test<2>(p, material), 2, n, s, {}, quiet());
  std::map<double, std::vector<double>> rows_eager;
  eager.on_step = [&](double t) { rows_eager[t] = compression_history_row(eager, p, eager.load_time(t)); };
  const auto re = eager.run();
  ASSERT_TRUE(re.completed);
  EXPECT_LE(re.largest_accepted_residual, 1e-2);
  std::size_t iterations_eager = 0, iterations_tolerant = 0;
  for (const auto &h : eager.residual_history())
    {
      iterations_eager += h.size();
      if (h.size() < 2)
        continue; // converged outright
      EXPECT_GT(h.back(), 0.4 * h[h.size() - 2]);
    }
  for (const auto &h : tolerant.residual_history())
    iterations_tolerant += h.size();
  EXPECT_LT(iterations_eager, iterations_tolerant);
  ASSERT_EQ(rows_eager.count(2.0), 1u);
  EXPECT_NEAR(rows_eager[2.0][2], loaded, (1e-2 + jitter / pc) * loaded);
}

/// The iteration budget ('accept after iterations'). With an exact tangent the first iterate of
/// every step is already at the jitter's floor: with a budget of 1 each step takes one iteration
/// (one material update), and the end state keeps the bound of the accepted imbalance, because
/// each step's residual takes up the last one's. With the twice-too-stiff tangent the first
/// iterates of the confinement are above the bound (||r|| about 0.7 of ||f_int||) and Newton
/// iterates on until one is under it. With the bound below the floor the budget accepts nothing.
TEST(NoiseFloor, AnIterationBudgetAcceptsTheFirstIterateUnderTheBoundOnly)
{
  const CompressionTestParameters p      = noisy_biaxial();
  const double                    jitter = noise_jitter;
  const auto   exact  = [jitter](const Point<2> &) { return std::make_unique<JitteryElastic>(jitter, 1.0); };
  const auto   stiff  = [jitter](const Point<2> &) { return std::make_unique<JitteryElastic>(jitter, 2.0); };
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.25;
  s.minimum_step = 0.1;
  NewtonSettings n;
  n.relative_tolerance      = 1e-6;
  n.absolute_tolerance      = 1e-9;
  n.stagnation_tolerance    = 1e-2;
  n.accept_after_iterations = 1;
  QuasiStaticProblem<2> budget(MPI_COMM_WORLD, compression_test<2>(p, exact), 2, n, s, {}, quiet());
  std::map<double, std::vector<double>> rows;
  budget.on_step = [&](double t) { rows[t] = compression_history_row(budget, p, budget.load_time(t)); };
  const auto r = budget.run();
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(r.cutbacks, 0u);
  EXPECT_EQ(r.steps_accepted_at_stagnation, r.steps);
  EXPECT_EQ(r.newton_iterations, r.steps);
  for (const auto &h : budget.residual_history())
    EXPECT_EQ(h.size(), 1u);
  EXPECT_LE(r.largest_accepted_residual, 1e-2);
  EXPECT_GT(r.largest_accepted_residual, 1e-6); // the floor: none met the tolerance itself
  const double pc     = p.confining_pressure;
  const double loaded = closed_form::elastic_biaxial_axial_stress(E, nu, pc, p.final_axial_strain);
  ASSERT_EQ(rows.count(2.0), 1u);
  EXPECT_NEAR(rows[2.0][2], loaded, (1e-2 + jitter / pc) * loaded);

  s.initial_step = s.maximum_step = 0.5; // the steps of the test above, whose floor is under 1e-2
  QuasiStaticProblem<2> on(MPI_COMM_WORLD, compression_test<2>(p, stiff), 2, n, s, {}, quiet());
  const auto ro = on.run();
  ASSERT_TRUE(ro.completed);
  EXPECT_LE(ro.largest_accepted_residual, 1e-2);
  // Confinement (t <= 1, two steps): the stiff tangent's first iterate takes half the pressure's
  // displacement, ||r|| near 0.7 of ||f_int||: not accepted, Newton halves it down to the
  // bound. Compression (displacement-driven, two steps): the first iterate is within the floor
  // and is accepted at once, where the stagnation test alone needs a second iteration.
  const auto &h = on.residual_history();
  ASSERT_EQ(h.size(), 4u);
  EXPECT_GE(h[0].size(), 3u);
  EXPECT_GE(h[1].size(), 3u);
  EXPECT_EQ(h[2].size(), 1u);
  EXPECT_EQ(h[3].size(), 1u);

  n.stagnation_tolerance = 1e-4;
  QuasiStaticProblem<2> tight(MPI_COMM_WORLD, compression_test<2>(p, exact), 2, n, s, {}, quiet());
  const auto rt = tight.run();
  EXPECT_FALSE(rt.completed);
  EXPECT_EQ(rt.steps_accepted_at_stagnation, 0u);
}

/// Linear elasticity that reports twice its stiffness as the tangent: the tangent's predictor
/// of a step then misses half the increment, the previous increment (on a linear path) none.
class StiffTangentElastic : public LinearElasticMaterial
{
public:
  StiffTangentElastic()
    : LinearElasticMaterial(E, nu)
  {}
  MaterialResponse update(const Tensor<2, 3> &H) override
  {
    MaterialResponse r = LinearElasticMaterial::update(H);
    r.tangent *= 2.0;
    return r;
  }
  std::unique_ptr<MaterialPoint> clone() const override { return std::make_unique<StiffTangentElastic>(*this); }
};

/// Linear extrapolation of the previous increment predicts a linear path exactly, and is not
/// carried across a reversal of the load program or a stage corner of the problem, where the
/// tangent's predictor takes over.
TEST(Extrapolation, PredictsALinearPathAndStopsAtCorners)
{
  CompressionTestParameters p;
  p.cells_across = 2, p.cells_high = 4, p.refinements = 0, p.final_axial_strain = 0.01;
  p.confining_pressure = 1e5;
  const auto material = [](const Point<2> &) { return std::make_unique<StiffTangentElastic>(); };
  NewtonSettings n = tight_newton();
  n.max_iterations = 100; // the halved predictor converges linearly (factor 1/2)
  // |r| after the predictor of each step
  auto first_residuals = [&](const BoundaryValueProblem<2> &bvp, LoadStepping s, bool extrapolate) {
    s.extrapolate = extrapolate;
    QuasiStaticProblem<2> problem(MPI_COMM_WORLD, bvp, 1, n, s, {}, quiet());
    EXPECT_TRUE(problem.run().completed);
    std::vector<double> r;
    for (const auto &h : problem.residual_history())
      r.push_back(h.front());
    return r;
  };
  {
    // Within the confinement stage (s < 1: tractions only, where the tangent's predictor is
    // off by half): up to s = 0.8, back to 0.4.
    auto bvp        = compression_test<2>(p, material);
    bvp.end_time    = 1.2;
    bvp.load_time   = [](double t) { return t <= 0.8 ? t : 1.6 - t; };
    bvp.breakpoints = {0.8};
    LoadStepping s;
    s.initial_step = s.maximum_step = 0.2; // t = 0.2, ..., 0.8 (the corner), 1.0, 1.2
    const auto plain = first_residuals(bvp, s, false), extra = first_residuals(bvp, s, true);
    ASSERT_EQ(plain.size(), 6u);
    ASSERT_EQ(extra.size(), 6u);
    EXPECT_EQ(extra[0], plain[0]); // nothing to extrapolate yet
    for (int k : {1, 2, 3, 5})     // steps that continue the previous one's path
      {
        EXPECT_GT(plain[k], 0.1 * plain[0]) << "step " << k + 1;
        EXPECT_LT(extra[k], 1e-6 * plain[k]) << "step " << k + 1;
      }
    // Step 5 reverses the load: both runs predict it with the tangent, from the same state
    // (converged to 1e-11 of the internal force).
    EXPECT_NEAR(extra[4], plain[4], 1e-6 * plain[4]);
  }
  {
    // The stage corner at s = 1 (confinement, then compression): the step that starts there
    // is predicted by the tangent, which is exact for the displacement-driven compression.
    LoadStepping s;
    s.initial_step = s.maximum_step = 0.5;
    const auto bvp   = compression_test<2>(p, material);
    const auto plain = first_residuals(bvp, s, false), extra = first_residuals(bvp, s, true);
    ASSERT_EQ(extra.size(), 4u);
    EXPECT_LT(extra[1], 1e-6 * plain[1]); // step 2 extrapolates step 1 (both confinement)
    EXPECT_LT(plain[2], 1e-6 * plain[0]);
    EXPECT_NEAR(extra[2], plain[2], 1e-6 * plain[0]); // step 3 starts at the corner: not extrapolated
  }
}
} // namespace

/// Linear elasticity that reports a quarter of its stiffness as the tangent, and records the
/// largest displacement-gradient component it is asked for from its second update after a commit or rollback
/// on (the first is the assembly at the committed state, before any Newton update).
class SoftTangentElastic : public LinearElasticMaterial
{
public:
  explicit SoftTangentElastic(std::shared_ptr<double> largest)
    : LinearElasticMaterial(E, nu)
    , largest_(std::move(largest))
  {}
  MaterialResponse update(const Tensor<2, 3> &H) override
  {
    if (++updates_ > 1)
      for (unsigned int i = 0; i < 2; ++i)
        for (unsigned int j = 0; j < 2; ++j)
          *largest_ = std::max(*largest_, std::abs(H[i][j]));
    MaterialResponse r = LinearElasticMaterial::update(H);
    r.tangent *= 0.25;
    return r;
  }
  void commit() override
  {
    LinearElasticMaterial::commit();
    updates_ = 0;
  }
  void rollback() override
  {
    LinearElasticMaterial::rollback();
    updates_ = 0;
  }
  std::unique_ptr<MaterialPoint> clone() const override { return std::make_unique<SoftTangentElastic>(*this); }

private:
  std::shared_ptr<double> largest_;
  int                     updates_ = 0;
};

/// The trust region on the strain of an iterate (NewtonSettings::max_iterate_strain). Under
/// the confining pressure (a traction) a tangent four times too soft overshoots: its first
/// update asks for 4 times the step's strain e*, the next for -8 e*. With the bound at 3 e*
/// the first is halved (to 2 e*); without it 4 e* and then -8 e* are assembled. Both runs end on
/// the closed-form elastic answer (the line search finishes the job), and only the bounded one
/// never asks a point for more than the bound. The compression that follows is
/// displacement-driven: its prescribed strain (5e-3 per step) stays within the bound.
TEST(TrustRegion, NoIterateAsksForMoreStrainThanTheBound)
{
  CompressionTestParameters p = noisy_biaxial();
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.5;
  s.minimum_step = 0.1;
  NewtonSettings n;
  n.relative_tolerance = 1e-8;
  n.absolute_tolerance = 1e-9;
  // Largest strain component of half the confinement (isotropic in-plane, plane strain).
  const double e_star = 0.5 * p.confining_pressure * (1 + nu) * (1 - 2 * nu) / E;
  const double bound  = 3 * e_star;
  const double loaded = closed_form::elastic_biaxial_axial_stress(E, nu, p.confining_pressure, p.final_axial_strain);
  for (const bool limited : {false, true})
    {
      auto largest        = std::make_shared<double>(0.0);
      const auto material = [largest](const Point<2> &) { return std::make_unique<SoftTangentElastic>(largest); };
      n.max_iterate_strain = limited ? bound : 0.0;
      QuasiStaticProblem<2> problem(MPI_COMM_WORLD, compression_test<2>(p, material), 2, n, s, {}, quiet());
      std::map<double, std::vector<double>> rows;
      problem.on_step = [&](double t) { rows[t] = compression_history_row(problem, p, problem.load_time(t)); };
      const auto r = problem.run();
      ASSERT_TRUE(r.completed) << (limited ? "bounded" : "unbounded");
      EXPECT_EQ(r.cutbacks, 0u);
      ASSERT_EQ(rows.count(2.0), 1u);
      EXPECT_NEAR(rows[2.0][2], loaded, 1e-6 * loaded);
      if (limited)
        {
          EXPECT_GT(r.limited_iterates, 0u);
          EXPECT_LE(*largest, bound * (1 + 1e-9));
        }
      else
        {
          EXPECT_EQ(r.limited_iterates, 0u);
          EXPECT_GT(*largest, 2 * bound); // the 8 e* the bound is there to refuse
        }
    }
}
