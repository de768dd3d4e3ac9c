// A coupled FEMxDEM problem whose cells stay in their elastic range against the finite-element
// solution of the same problem with each cell's own measured elastic tangent (issue 6, tests).
//
// The cells: the 150-grain packing at 1 kPa of the DEM tests, Cundall-Strack springs, a linear
// normal dashpot, friction raised so that no contact slides. Each update runs a fixed number of
// steps (relaxation off, the inertial-number bound never active), so an update is the map
// H -> sigma(H) of a damped linear dynamical system as long as no contact opens, closes or slides: exactly affine,
// sigma(H) = sigma(0) + C : sym(H). C is measured on the cell itself by finite differences
// (six runs of 1e-8 strain). The finite-element reference then uses sigma(0) + C : eps at every
// Gauss point, the coupled problem runs the cells. Both solve the same equilibrium: a rigid
// strip footing pressed by 1e-9 m (strains ~1e-8) into a 0.05 m x 0.1 m plane-strain block
// held at its initial stress by tractions sigma_0 . n on its faces. The answers agree to within
// the cells' departure from linearity if the coupling (plane-strain embedding, Voigt conversions, stress
// transfer, trial/commit) is right and the cells are linear; the test also checks linearity
// directly (+H and -H are symmetric about sigma(0)). Measured: the coupled and FE answers differ
// by 3e-6 (footing force) and 1.5e-7 (lateral displacement) of what the settlement adds.
//
// Why 1e-8: at 1e-6 strain, the weakest contacts of some packings open or close (their overlaps
// are below the increment's relative displacements): of six seeds of the 150-grain packing,
// two gave an asymmetry of 5e-4 and 6e-3 (the others 4e-6), which no linear model can match.
// At 1e-8 all six give 3e-8.
#include <deal.II/grid/grid_generator.h>

#include <cmath>

#include "coupling/dem_material_point.h"
#include "fem/boundary_problems.h"
#include "fem/quasi_static_problem.h"
#include "tests/dem/common.h"
#include "tests/fem/fem_test_main.h"

using namespace meniscus;
using dealii::Point;

namespace
{
/// Strain of the probes and the increments, and the settlement that strains the block by about
/// as much [-] (see the head of the file).
constexpr double strain = 1e-8;
constexpr double width = 0.05, height = 0.1, footing_half_width = 0.0125, settlement = 0.1 * strain;

/// sigma = sigma_0 + C : eps, eps from the start (a test-local linear material).
class LinearisedCell : public fem::MaterialPoint
{
public:
  LinearisedCell(const fem::SymmetricTensor<2, 3> &s0, const fem::SymmetricTensor<4, 3> &C) : s0_(s0), C_(C) {}
  fem::MaterialResponse update(const fem::Tensor<2, 3> &H) override
  {
    trial_ = committed_ + dealii::symmetrize(H);
    return {stress(), C_};
  }
  void commit() override { committed_ = trial_; }
  void rollback() override { trial_ = committed_; }
  fem::SymmetricTensor<2, 3> stress() const override { return s0_ + C_ * trial_; }
  void pack(std::vector<char> &) const override {}
  void unpack(const std::vector<char> &, std::size_t &) override {}
  double cost() const override { return 1.0; }
  std::vector<std::string> field_names() const override { return {}; }
  std::vector<double> field_values() const override { return {}; }
  std::unique_ptr<fem::MaterialPoint> clone() const override { return std::make_unique<LinearisedCell>(*this); }

private:
  fem::SymmetricTensor<2, 3> s0_, committed_, trial_;
  fem::SymmetricTensor<4, 3> C_;
};

std::shared_ptr<coupling::DemPointSettings> linear_cell_settings()
{
  auto s = std::make_shared<coupling::DemPointSettings>();
  s->homogenization.relax.max_steps   = 0;
  s->homogenization.min_steps         = 50;
  s->homogenization.inertial_number   = 1.0; // the step count is always min_steps
  s->homogenization.max_strain_per_step = 1.0;
  s->reuse_unchanged_increment = false;     // H = 0 runs the cell too: sigma(0), not sigma_committed
  return s;
}

/// The footing problem with the given material and initial stress (2x2 in-plane block used).
fem::BoundaryValueProblem<2> footing_block(fem::MaterialFactory<2> material, const fem::SymmetricTensor<2, 3> &s0)
{
  fem::BoundaryValueProblem<2> bvp;
  bvp.name     = "elastic-range footing";
  bvp.material = std::move(material);
  bvp.make_mesh = [](dealii::parallel::distributed::Triangulation<2> &tria) {
    dealii::GridGenerator::subdivided_hyper_rectangle(tria, {4, 4}, Point<2>(0, 0), Point<2>(width, height));
    for (const auto &cell : tria.active_cell_iterators())
      for (const auto f : cell->face_indices())
        if (cell->face(f)->at_boundary())
          {
            const auto c = cell->face(f)->center();
            auto id = fem::boundary::right;
            if (c[0] < 1e-12)
              id = fem::boundary::left;
            else if (c[1] < 1e-12)
              id = fem::boundary::bottom;
            else if (c[1] > height - 1e-12)
              id = c[0] < footing_half_width ? fem::boundary::footing : fem::boundary::top;
            cell->face(f)->set_boundary_id(id);
          }
  };
  const auto zero = [](const Point<2> &, double) { return 0.0; };
  const auto fixed = [](fem::boundary_id b, unsigned int component, auto value) {
    fem::DisplacementCondition<2> c{};
    c.boundary  = b;
    c.component = component;
    c.value     = value;
    return c;
  };
  bvp.displacements.push_back(fixed(fem::boundary::left, 0, zero));   // symmetry plane
  bvp.displacements.push_back(fixed(fem::boundary::bottom, 1, zero)); // smooth base
  bvp.displacements.push_back(
    fixed(fem::boundary::footing, 1, [](const Point<2> &, double t) { return -settlement * t; }));
  bvp.displacements.push_back(fixed(fem::boundary::footing, 0, zero)); // rough footing
  dealii::Tensor<2, 2> s;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      s[i][j] = s0[i][j];
  // Every face but the footing carries sigma_0 . n: on the symmetry plane and the base it is the
  // shear part sigma_0,xy that the supports there (normal only) do not take.
  for (const auto b : {fem::boundary::left, fem::boundary::right, fem::boundary::bottom, fem::boundary::top})
    bvp.tractions.push_back({b, [s](const Point<2> &, const dealii::Tensor<1, 2> &n, double) { return s * n; }});
  bvp.end_time = 1.0;
  return bvp;
}

struct Answer
{
  double footing_force, right_face_displacement, top_settlement;
};

Answer solve(fem::MaterialFactory<2> material, const fem::SymmetricTensor<2, 3> &s0)
{
  fem::NewtonSettings newton;
  newton.relative_tolerance = 1e-10; // DEM round-off leaves ~5e-12 of the force scale
  newton.absolute_tolerance = 1e-14;
  newton.max_iterations     = 30;
  fem::LoadStepping stepping;
  stepping.initial_step = stepping.maximum_step = 1.0;
  fem::OutputSettings output;
  output.verbose = false;
  fem::QuasiStaticProblem<2> problem(MPI_COMM_WORLD, footing_block(std::move(material), s0), 1, newton, stepping, {}, output);
  Answer a{};
  problem.on_step = [&](double) {
    a.footing_force           = problem.reaction(fem::boundary::footing)[1];
    a.right_face_displacement = problem.max_abs_displacement(fem::boundary::right, 0);
    a.top_settlement          = problem.max_abs_displacement(fem::boundary::top, 1);
  };
  EXPECT_TRUE(problem.run().completed);
  return a;
}
} // namespace

TEST(CoupledElasticRange, CellsMatchTheFemWithTheirOwnMeasuredTangent)
{
  const auto settings = linear_cell_settings();
  // The packing of the DEM tests with friction raised to 10: no contact is at its Coulomb limit,
  // so none slides under these strains (with mu = 0.4 a few do, and the map is piecewise linear:
  // the asymmetry below is then 1e-3).
  dem::PeriodicCell cell = dem::testing::loaded_packing();
  cell.material.friction = 10.0;

  // The cell's own answer at H = 0 and its finite-difference tangent, from DEM runs.
  auto measuring = std::make_shared<coupling::DemPointSettings>(*settings);
  measuring->tangent      = coupling::TangentKind::perturbation;
  measuring->perturbation = strain;
  coupling::DemMaterialPoint probe(measuring, cell);
  const fem::MaterialResponse at_rest = probe.update(fem::Tensor<2, 3>());
  const fem::SymmetricTensor<2, 3> s0 = at_rest.stress;
  const fem::SymmetricTensor<4, 3> C  = at_rest.tangent;
  ASSERT_GT(-s0[1][1], 500.0); // the packing is loaded (~1 kPa)

  // Linearity of the cell map over the strains of the problem: +H and -H symmetric about s0.
  // What remains (3e-8 measured) is the map's smooth non-linearity, and contacts opening or
  // closing would add to it (see the head of the file); it bounds how close a linear model can
  // be, hence the 1e-4 of the comparisons below. (Before the increment ran
  // without the cell's leftover local damping, this was 1e-3: Cundall damping is not smooth.)
  {
    fem::Tensor<2, 3> H;
    H[0][0] = strain, H[1][1] = -2 * strain, H[0][1] = H[1][0] = 0.7 * strain;
    coupling::DemMaterialPoint a(settings, cell), b(settings, cell);
    const auto plus = a.update(H), minus = b.update(-H);
    const double asymmetry = (plus.stress + minus.stress - 2 * s0).norm() / (plus.stress - minus.stress).norm();
    std::cout << "cell asymmetry |s(+H) + s(-H) - 2 s(0)| / |s(+H) - s(-H)| = " << asymmetry << "\n";
    EXPECT_LT(asymmetry, 1e-4);
  }

  // The coupled run uses the perturbation tangent: the exact Jacobian of a linear cell, so that
  // Newton meets the tight tolerance in a few iterations (the network stiffness is the affine,
  // unrelaxed one and would converge linearly).
  auto coupled_settings = std::make_shared<coupling::DemPointSettings>(*measuring);
  const Answer coupled = solve([&](const Point<2> &) { return std::make_unique<coupling::DemMaterialPoint>(coupled_settings, cell); }, s0);
  const Answer linear  = solve([&](const Point<2> &) { return std::make_unique<LinearisedCell>(s0, C); }, s0);
  // Without the settlement both hold the footing force sigma_0,yy * B/2 (reaction of the
  // initial stress): compare what the settlement adds.
  const double initial = s0[1][1] * footing_half_width;
  std::cout << "footing force added by the settlement: coupled " << coupled.footing_force - initial
            << " N/m, linear FEM " << linear.footing_force - initial << " N/m; |u_x| right face "
            << coupled.right_face_displacement << " / " << linear.right_face_displacement << " m; top "
            << coupled.top_settlement << " / " << linear.top_settlement << " m\n";
  std::cout << "relative differences: force " << (coupled.footing_force - linear.footing_force) / (linear.footing_force - initial)
            << ", right " << coupled.right_face_displacement / linear.right_face_displacement - 1 << ", top "
            << coupled.top_settlement / linear.top_settlement - 1 << "\n";
  const double added = linear.footing_force - initial;
  // the settlement did load the block (1e-3 of the initial force per 1e-6 of strain)
  ASSERT_GT(std::abs(added), 1e-3 * (strain / 1e-6) * std::abs(initial));
  EXPECT_NEAR(coupled.footing_force - initial, added, 1e-4 * std::abs(added));
  EXPECT_NEAR(coupled.right_face_displacement, linear.right_face_displacement, 1e-4 * linear.right_face_displacement);
  EXPECT_NEAR(coupled.top_settlement, linear.top_settlement, 1e-4 * linear.top_settlement);
}
