// Approximate material answers (MaterialPoint::approximate, set_exact): the problem never
// commits one, confirms a step converged on them with exact answers, and when that
// confirmation fails goes on with exact answers only, judging the noise floor against exact
// residuals alone.
#include <gtest/gtest.h>

#include "fem/boundary_problems.h"
#include "fem/materials.h"
#include "tests/fem/elastic_biaxial.h"
#include "tests/fem/fem_test_main.h"

using namespace meniscus::fem;

namespace
{
struct Log
{
  unsigned int approximate_answers = 0, exact_answers = 0;
  /// approximate answers after an exact one in the same step, and commits of approximate answers
  unsigned int approximate_after_exact = 0, approximate_commits = 0;
};

/// Linear elasticity whose approximate answers overstate the stress by a factor 1 + bias (as
/// an unrelaxed DEM cell or a tangent extrapolation misses the exact answer): a material whose
/// approximate equilibrium is not the exact one.
class BiasedElastic : public LinearElasticMaterial
{
public:
  BiasedElastic(double E, double nu, double bias, Log *log)
    : LinearElasticMaterial(E, nu)
    , bias_(bias)
    , log_(log)
  {}
  MaterialResponse update(const Tensor<2, 3> &H) override
  {
    MaterialResponse r = LinearElasticMaterial::update(H);
    approximate_       = !exact_;
    if (approximate_)
      {
        r.stress *= 1.0 + bias_;
        ++log_->approximate_answers;
        log_->approximate_after_exact += exact_seen_;
      }
    else
      {
        ++log_->exact_answers;
        exact_seen_ = true;
      }
    return r;
  }
  void commit() override
  {
    log_->approximate_commits += approximate_;
    exact_seen_ = false;
    LinearElasticMaterial::commit();
  }
  void rollback() override
  {
    exact_seen_ = false;
    LinearElasticMaterial::rollback();
  }
  bool approximate() const override { return approximate_; }
  void set_exact(bool exact) override { exact_ = exact; }
  std::unique_ptr<MaterialPoint> clone() const override { return std::make_unique<BiasedElastic>(*this); }

private:
  double bias_;
  Log   *log_;
  bool   exact_ = false, approximate_ = false, exact_seen_ = false;
};
} // namespace

/// Newton converges on the biased answers; the exact re-check misses by about the bias (5 % of
/// the internal force, above the 1e-11 tolerance and below the 0.5 noise-floor bound). The
/// re-check must not be taken for the noise floor (the exact residual is larger than the
/// approximate one it follows, which says nothing of noise): the step goes on with exact answers
/// only and ends at the exact elastic solution. Accepting it at the floor would commit the
/// biased equilibrium, 5 % off the closed form.
TEST(ApproximateAnswers, AFailedRecheckGoesOnWithExactAnswersToTheExactSolution)
{
  const double E = 1e7, nu = 0.3;
  CompressionTestParameters p;
  p.cells_across = 2, p.cells_high = 4, p.refinements = 0, p.final_axial_strain = 0.01;
  p.confining_pressure = 1e4;
  Log log;
  const auto material = [&](const dealii::Point<2> &) -> std::unique_ptr<MaterialPoint> {
    return std::make_unique<BiasedElastic>(E, nu, 0.05, &log);
  };
  LoadStepping s;
  s.initial_step = s.maximum_step = 0.5;
  NewtonSettings n;
  n.relative_tolerance   = 1e-11;
  n.absolute_tolerance   = 1e-12;
  n.stagnation_tolerance = 0.5;
  OutputSettings o;
  o.verbose = false;
  QuasiStaticProblem<2> problem(MPI_COMM_SELF, compression_test<2>(p, material), 2, n, s, {}, o);
  std::vector<double> last_row;
  problem.on_step = [&](double t) { last_row = compression_history_row(problem, p, problem.load_time(t)); };
  const auto r = problem.run();
  ASSERT_TRUE(r.completed);
  EXPECT_EQ(r.cutbacks, 0u);
  EXPECT_EQ(r.steps_accepted_at_stagnation, 0u);
  // every step converged on approximate answers first, and every confirmation failed
  EXPECT_EQ(r.exact_rechecks, r.steps);
  EXPECT_EQ(r.failed_rechecks, r.steps);
  EXPECT_GT(log.approximate_answers, 0u);
  EXPECT_GT(log.exact_answers, 0u);
  EXPECT_EQ(log.approximate_after_exact, 0u);
  EXPECT_EQ(log.approximate_commits, 0u);
  const double loaded = closed_form::elastic_biaxial_axial_stress(E, nu, p.confining_pressure, p.final_axial_strain);
  ASSERT_FALSE(last_row.empty());
  EXPECT_NEAR(last_row[2], loaded, 1e-8 * loaded);
}
