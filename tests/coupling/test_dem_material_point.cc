// The DEM material point: trial/commit/rollback semantics, exact state transfer, tangent.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>

#include "coupling/dem_material_point.h"
#include "tests/dem/common.h"

using namespace meniscus;
using namespace meniscus::coupling;

namespace
{
std::shared_ptr<const DemPointSettings> settings()
{
  auto s = std::make_shared<DemPointSettings>();
  s->homogenization.relax.max_steps = 400;
  return s;
}

/// A point restored from what `from` packs (a checkpoint or a migration), on another packing.
DemMaterialPoint restored_copy(const DemMaterialPoint &from, std::shared_ptr<const DemPointSettings> s)
{
  std::vector<char> buffer;
  from.pack(buffer);
  DemMaterialPoint to(std::move(s), dem::testing::loaded_packing());
  std::size_t pos = 0;
  to.unpack(buffer, pos);
  EXPECT_EQ(pos, buffer.size());
  return to;
}

fem::Tensor<2, 3> compression(double e)
{
  fem::Tensor<2, 3> H;
  H[1][1] = -e; // plane strain: only in-plane components
  H[0][1] = 0.3 * e;
  return H;
}

/// Steps of 1e-4 compression, each committed: every one must have run the cell.
void expect_every_step_runs_the_dem(DemMaterialPoint &mp, int steps)
{
  const auto runs0 = dem_update_stats().wall_s.size();
  for (int step = 1; step <= steps; ++step)
    {
      mp.update(compression(1e-4));
      mp.commit();
      EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + step);
    }
}
} // namespace

TEST(DemMaterialPoint, UpdateRestartsFromCommittedState)
{
  DemMaterialPoint mp(settings(), dem::testing::loaded_packing());
  const auto r1 = mp.update(compression(1e-4));
  const auto r2 = mp.update(compression(1e-4)); // a second Newton iteration, same increment
  EXPECT_EQ((r1.stress - r2.stress).norm(), 0.0); // deterministic, from the same committed cell
  // compression along y makes sigma_yy more compressive (tension positive)
  EXPECT_LT(r1.stress[1][1], mp.committed_cell().stress()(1, 1));
  mp.rollback();
  const dem::Mat3 s0 = mp.committed_cell().stress();
  EXPECT_EQ((coupling::to_eigen(fem::Tensor<2, 3>(mp.stress())) - 0.5 * (s0 + s0.transpose())).norm(), 0.0);
  const double ezz_before = mp.committed_cell().strain(2, 2);
  mp.update(compression(1e-4));
  mp.commit();
  // after commit the committed cell is the accepted trial: same stress, no recomputation
  EXPECT_EQ((mp.stress() - r1.stress).norm(), 0.0);
  // the out-of-plane strain stayed zero
  EXPECT_EQ(mp.committed_cell().strain(2, 2), ezz_before);
}

TEST(DemMaterialPoint, PackUnpackIsExact)
{
  DemMaterialPoint a(settings(), dem::testing::loaded_packing());
  a.update(compression(2e-4));
  a.commit();
  DemMaterialPoint b = restored_copy(a, settings());
  const auto ra = a.update(compression(1e-4));
  const auto rb = b.update(compression(1e-4));
  EXPECT_EQ((ra.stress - rb.stress).norm(), 0.0);
}

TEST(DemMaterialPoint, NetworkTangentPredictsSmallIncrements)
{
  // The network stiffness is the affine (unrelaxed) response: for an increment small enough
  // that no contact opens or slides, the stress change of the increment alone (before
  // relaxation) matches it to first order.
  auto s = std::make_shared<DemPointSettings>();
  s->homogenization.relax.max_steps = 0;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const dem::Mat6 C = dem::network_stiffness(mp.committed_cell());
  const double e = 2e-7;
  const auto r = mp.update(compression(e));
  const dem::Mat3 ds = coupling::to_eigen(fem::Tensor<2, 3>(r.stress)) - mp.committed_cell().stress();
  // predicted: C : sym(H)
  dem::Vec3 dummy;
  (void)dummy;
  Eigen::Matrix<double, 6, 1> eps;
  eps << 0, -e, 0, 0, 0, 0.15 * e; // tensor shear eps_xy = (H_xy + H_yx)/2
  const Eigen::Matrix<double, 6, 1> pred = C * eps;
  // dynamics inside the increment (dashpots, inertia) make the measured change differ; the
  // normal component must agree within 30 %, which is what a Newton iteration needs.
  EXPECT_NEAR(ds(1, 1), pred[1], 0.3 * std::abs(pred[1]));
  EXPECT_GT(C.diagonal().minCoeff(), 0.0);
}

TEST(DemMaterialPoint, LostNetworkGivesFlaggedFallback)
{
  DemMaterialPoint mp(settings(), dem::testing::loaded_packing());
  fem::Tensor<2, 3> H;
  H[0][0] = H[1][1] = 0.05; // 5 % extension in the plane: the dry cell falls apart
  const auto r = mp.update(H);
  EXPECT_TRUE(mp.last_response().fallback);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_TRUE(std::isfinite(r.stress[i][j]));
  EXPECT_GT(r.tangent[0][0][0][0], 0.0);
  const auto f     = mp.field_values();
  const auto names = mp.field_names();
  const auto it    = std::find(names.begin(), names.end(), "fallback_tangent [-]");
  ASSERT_NE(it, names.end());
  EXPECT_EQ(f[it - names.begin()], 1.0); // fallback flag exposed as a field
}

TEST(DemMaterialPoint, AnIncrementTheCellCannotTakeFailsOnlyItsTrial)
{
  // Fast straining (1e-3 per step): the point is to crush the cell, not to do it quasi-statically.
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->homogenization.inertial_number     = 1.0;
  s->homogenization.max_strain_per_step = 1e-3;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const dem::Mat3 s0 = mp.committed_cell().stress();
  const auto      r1 = mp.update(compression(1e-4));
  fem::Tensor<2, 3> crush;
  crush[1][1] = -3.0; // the cell height along y to exp(-3) = 5 %: thinner than its largest grains
  EXPECT_THROW(mp.update(crush), fem::TrialStateError);
  // Nothing of the failed trial is left for a commit to take: the committed cell stays.
  mp.commit();
  EXPECT_EQ((mp.committed_cell().stress() - s0).norm(), 0.0);
  // The increment answered before the failure runs again from that cell, to the same answer.
  const auto r2 = mp.update(compression(1e-4));
  EXPECT_EQ((r1.stress - r2.stress).norm(), 0.0);
}

TEST(DemMaterialPoint, AWildIncrementFailsBeforeAnyDemStep)
{
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->homogenization.inertial_number      = 1.0;
  s->homogenization.max_strain_per_step  = 1e-3;
  s->homogenization.max_increment_strain = 0.2;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  fem::Tensor<2, 3> wild;
  wild[0][1] = 0.25; // a shear of 0.25 in one update: above the bound
  try
    {
      mp.update(wild);
      ADD_FAILURE() << "an increment above 'maximum strain per update' ran";
    }
  catch (const fem::TrialStateError &e)
    {
      EXPECT_NE(std::string(e.what()).find("maximum strain per update"), std::string::npos) << e.what();
    }
  // Refused before any DEM step: the trial cell is still the committed one.
  EXPECT_EQ(mp.trial_cell().step_count, mp.committed_cell().step_count);
  wild[0][1] = 0.15; // below the bound: runs
  const auto r = mp.update(wild);
  EXPECT_GT(r.stress.norm(), 0.0);
  EXPECT_GT(mp.trial_cell().step_count, mp.committed_cell().step_count);
}

TEST(DemMaterialPoint, ZeroAndRepeatedIncrementsReuseTheirAnswer)
{
  // The committed state is the answer to a zero increment, and an increment equal bit for bit
  // to the one of the answer held is answered by it: no DEM run, the same numbers.
  DemMaterialPoint mp(settings(), dem::testing::loaded_packing());
  const auto runs0 = dem_update_stats().wall_s.size();
  const auto r0    = mp.update(fem::Tensor<2, 3>());
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0); // no DEM run for H = 0
  EXPECT_EQ((r0.stress - mp.stress()).norm(), 0.0);
  const dem::Mat3 s0 = mp.committed_cell().stress();
  EXPECT_EQ((coupling::to_eigen(fem::Tensor<2, 3>(r0.stress)) - 0.5 * (s0 + s0.transpose())).norm(), 0.0);
  mp.commit(); // committing the zero increment keeps the committed cell
  EXPECT_EQ((coupling::to_eigen(fem::Tensor<2, 3>(mp.stress())) - 0.5 * (s0 + s0.transpose())).norm(), 0.0);
  const auto r1 = mp.update(compression(1e-4));
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + 1);
  const auto r2 = mp.update(compression(1e-4));
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + 1); // reused
  EXPECT_EQ((r1.stress - r2.stress).norm(), 0.0);
  // without the switch the same increment runs the cell again, with the same result
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->reuse_unchanged_increment = false;
  DemMaterialPoint other(s, dem::testing::loaded_packing());
  const auto r3 = other.update(compression(1e-4));
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + 2);
  EXPECT_EQ((r1.stress - r3.stress).norm(), 0.0);
}

TEST(DemMaterialPoint, TangentAnswersAreNeverCommitted)
{
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->tangent_answer_tolerance = 1e-5;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const auto a = mp.update(compression(1e-4));
  EXPECT_FALSE(mp.approximate());
  fem::Tensor<2, 3> H = compression(1e-4);
  H[1][1] -= 5e-6; // below the tolerance: answered from the tangent of the answer above
  const auto b = mp.update(H);
  EXPECT_TRUE(mp.approximate());
  // sigma_a + C_a : d eps with d eps_yy = -5e-6 (tension positive, Voigt with tensor shears)
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(b.stress[i][j], a.stress[i][j] + a.tangent[i][j][1][1] * -5e-6, 1e-9 * std::abs(a.stress[1][1]));
  EXPECT_THROW(mp.commit(), std::logic_error);
  mp.set_exact(true);
  const auto c = mp.update(H); // the forced re-check runs the cell
  EXPECT_FALSE(mp.approximate());
  EXPECT_NE((c.stress - b.stress).norm(), 0.0);
  mp.commit();
  EXPECT_EQ((mp.stress() - c.stress).norm(), 0.0);
  H[1][1] -= 5e-5; // above the tolerance: a DEM run even when approximations are allowed
  mp.set_exact(false);
  mp.update(H);
  EXPECT_FALSE(mp.approximate());
}

TEST(DemMaterialPoint, WaterProgramWetsTheTrialAndNeverTheCommittedCell)
{
  // w(t) = 0 up to t = 1, then 1 %: at t = 1 the committed (dry) state still answers a zero
  // increment; at t = 2 a zero increment must run the cell, wetted first at the committed
  // structure (the same numbers as doing it by hand), and only commit() makes the water stay.
  const auto w_of_t = [](double t) { return t > 1.0 ? 0.01 : 0.0; };
  DemMaterialPoint mp(settings(), dem::testing::loaded_packing(), w_of_t);
  const auto runs0 = dem_update_stats().wall_s.size();
  mp.set_time(1.0);
  mp.update(fem::Tensor<2, 3>());
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0); // no change of water: reused
  mp.set_time(2.0);
  const auto wet = mp.update(fem::Tensor<2, 3>());
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + 1);
  EXPECT_EQ(mp.committed_cell().water.content, 0.0);
  dem::PeriodicCell by_hand = dem::testing::loaded_packing();
  by_hand.set_water_content(0.01);
  const auto expected = dem::apply_increment(by_hand, dem::Mat3::Zero(), settings()->homogenization);
  EXPECT_EQ((coupling::to_eigen(fem::Tensor<2, 3>(wet.stress)) - expected.stress).norm(), 0.0);
  EXPECT_GT(by_hand.n_bridges(), 0u);
  mp.rollback();
  EXPECT_EQ(mp.committed_cell().water.content, 0.0);
  mp.update(fem::Tensor<2, 3>());
  mp.commit();
  EXPECT_EQ(mp.committed_cell().water.content, 0.01);
  EXPECT_EQ(mp.committed_cell().n_bridges(), by_hand.n_bridges());
  // the wetted state is now committed: a zero increment at the same time is reused again
  const auto runs1 = dem_update_stats().wall_s.size();
  mp.update(fem::Tensor<2, 3>());
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs1);
}

namespace
{
fem::Tensor<2, 3> to_tensor(const dem::Mat3 &m)
{
  fem::Tensor<2, 3> t;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      t[i][j] = m(i, j);
  return t;
}
} // namespace

TEST(DemMaterialPoint, SkippedStepsAnswerFromTheTangentAndTheRecheckCatchesUp)
{
  // Skipping on, the error gate wide open (this test is about the mechanics, the gate is
  // tested below): after a first DEM step, two steps are answered sigma_d + C_d : sym(G) with
  // no DEM run, and the forced re-check drives the cell through the whole G = (I + h)^3 - I.
  // A point that never skips, given G in one step, must hold the very same cell and stress.
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->skip_strain_tolerance = 1e-3;
  s->skip_error_tolerance  = 1e30;
  s->max_skipped_steps     = 2;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const fem::Tensor<2, 3> h = compression(1e-4);
  const auto first          = mp.update(h);
  mp.commit();
  const auto runs0   = dem_update_stats().wall_s.size();
  const auto checks0 = dem_update_stats().recheck_errors.size();
  const dem::Mat3 he = coupling::to_eigen(h);
  dem::Mat3 G = dem::Mat3::Zero();
  for (int step = 0; step < 2; ++step)
    {
      const auto r = mp.update(h);
      G = he + G + he * G; // the composition as the point writes it, to the last bit
      EXPECT_EQ(dem_update_stats().wall_s.size(), runs0); // no DEM run
      EXPECT_FALSE(mp.approximate());                      // and nothing to re-check in-step
      const fem::SymmetricTensor<2, 3> predicted = first.stress + first.tangent * coupling::to_symmetric_tensor(G);
      EXPECT_LE((r.stress - predicted).norm(), 1e-12 * first.stress.norm());
      mp.commit();
    }
  const auto recheck = mp.update(h);
  G = he + G + he * G;
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + 1);
  mp.commit();
  EXPECT_EQ(dem_update_stats().recheck_errors.size(), checks0 + 1); // a forced re-check

  auto plain = std::make_shared<DemPointSettings>(*settings());
  DemMaterialPoint other(plain, dem::testing::loaded_packing());
  other.update(h);
  other.commit();
  const auto direct = other.update(to_tensor(G));
  EXPECT_EQ((recheck.stress - direct.stress).norm(), 0.0);
  other.commit();
  EXPECT_EQ(mp.committed_cell().serialize(), other.committed_cell().serialize());

  // The indicator of the re-check is the tangent's miss over the skipped steps.
  const fem::SymmetricTensor<2, 3> predicted = first.stress + first.tangent * coupling::to_symmetric_tensor(G);
  const double expected = (recheck.stress - predicted).norm() / recheck.stress.norm();
  EXPECT_NEAR(dem_update_stats().recheck_errors.back(), expected, 1e-12);
  const auto names = mp.field_names();
  const auto f     = mp.field_values();
  EXPECT_EQ(f[std::find(names.begin(), names.end(), "skipped_steps [-]") - names.begin()], 2.0);
  EXPECT_NEAR(f[std::find(names.begin(), names.end(), "tangent_error_indicator [-]") - names.begin()], expected, 1e-12);
}

TEST(DemMaterialPoint, SkippingIsGatedByTheErrorIndicatorAndTheStrain)
{
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->skip_strain_tolerance = 1e-3;
  s->skip_error_tolerance  = 0.0; // no DEM answer predicts a sliding packing exactly
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  expect_every_step_runs_the_dem(mp, 3);
  // the gate open, but the step's strain above the tolerance: the cell runs
  auto wide = std::make_shared<DemPointSettings>(*s);
  wide->skip_error_tolerance = 1e30;
  DemMaterialPoint big(wide, dem::testing::loaded_packing());
  big.update(compression(1e-4));
  big.commit();
  const auto runs1 = dem_update_stats().wall_s.size();
  big.update(compression(2e-3));
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs1 + 1);
  // in the same step, a small increment that would pass the gate still runs the cell: a point
  // that has run the DEM in a step keeps doing so until the step ends
  big.update(compression(1e-4));
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs1 + 2);
  // a checkpointed point with skipped strain continues exactly
  big.rollback();
  big.update(compression(1e-4));
  EXPECT_EQ(dem_update_stats().wall_s.size(), runs1 + 2); // a new step: skipped
  big.commit();
  DemMaterialPoint restored = restored_copy(big, wide);
  const auto a = big.update(compression(5e-4));
  const auto b = restored.update(compression(5e-4));
  EXPECT_EQ((a.stress - b.stress).norm(), 0.0);
}

TEST(DemMaterialPoint, SecantTangentReproducesTheIncrementJustRun)
{
  // The secant tangent is the network stiffness corrected so that C : sym(H) is the stress
  // change the cell has just produced, from the committed state, as long as the stiffness
  // along H lies within the bounds of dem::secant_update (checked here independently).
  auto s     = std::make_shared<DemPointSettings>(*settings());
  s->tangent = TangentKind::secant;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const dem::Mat3 s0 = mp.committed_cell().stress();
  mp.update(compression(1e-4));
  const dem::Mat3 s1 = mp.last_response().stress;
  const dem::Mat6 C  = mp.last_response().tangent;
  const dem::Mat6 N  = dem::network_stiffness(mp.trial_cell());
  dem::Vec6 e, ds;
  e << 0, -1e-4, 0, 0, 0, 0.15e-4;
  const dem::Mat3 d = 0.5 * ((s1 - s0) + (s1 - s0).transpose());
  for (int p = 0; p < 6; ++p)
    ds[p] = d(dem::voigt_i[p], dem::voigt_j[p]);
  const dem::Vec6 We = dem::energy_weighted(e);
  const double network_along  = We.dot(N * e) / We.dot(e);
  const double measured_along = We.dot(ds) / We.dot(e);
  ASSERT_GT(measured_along, 0.02 * network_along); // compression of a loaded packing stiffens it
  ASSERT_LT(measured_along, network_along);        // relaxation makes it softer than affine
  EXPECT_LT((C * e - ds).norm(), 1e-9 * ds.norm());
  // and it is not the plain network stiffness, which misses the relaxed change
  EXPECT_GT((N * e - ds).norm(), 1e-3 * ds.norm());
}

namespace
{
/// Mohr-Coulomb mobilisation written out independently of fem::mohr_coulomb_mobilisation:
/// principal stresses of the compression-positive stress by Eigen's symmetric eigensolver.
double mobilised(const dem::Mat3 &stress, double c, double phi)
{
  const Eigen::SelfAdjointEigenSolver<dem::Mat3> eig(-0.5 * (stress + stress.transpose()));
  const double s3 = eig.eigenvalues()[0], s1 = eig.eigenvalues()[2]; // ascending
  return (s1 - s3) / ((s1 + s3) * std::sin(phi) + 2 * c * std::cos(phi));
}

std::size_t field(const DemMaterialPoint &mp, const std::string &name)
{
  const auto names = mp.field_names();
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}
} // namespace

TEST(DemMaterialPoint, AnUnusableTangentReachesTheFemAsTheFlaggedFallback)
{
  // Probes of 1e-300 strain change no bit of the cell, so the finite-difference tangent is
  // exactly zero: singular. The FE side must get the flagged fallback instead.
  auto s          = std::make_shared<DemPointSettings>(*settings());
  s->tangent      = TangentKind::perturbation;
  s->perturbation = 1e-300;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  const auto r = mp.update(compression(1e-4));
  EXPECT_TRUE(mp.last_response().fallback);
  EXPECT_TRUE(mp.last_response().tangent.allFinite());
  const dem::Mat6 fallback = dem::isotropic_stiffness(s->homogenization.fallback_modulus, 0.2);
  EXPECT_EQ((mp.last_response().tangent - fallback).norm(), 0.0);
  EXPECT_EQ(r.tangent[0][0][0][0], fallback(0, 0));
  EXPECT_EQ(mp.field_values()[field(mp, "fallback_tangent [-]")], 1.0);

  // Probes that do strain the cell give a usable tangent: no fallback.
  auto t          = std::make_shared<DemPointSettings>(*s);
  t->perturbation = 1e-5;
  DemMaterialPoint probed(t, dem::testing::loaded_packing());
  probed.update(compression(1e-4));
  EXPECT_FALSE(probed.last_response().fallback);
  EXPECT_TRUE(dem::usable_tangent(probed.last_response().tangent));
}


TEST(DemMaterialPoint, SurrogateAnswersInsideTheYieldRatioAndRunsTheDemBeyondIt)
{
  // After one DEM step, the next step's surrogate answer is sigma_d + C_d : sym(h). The gate
  // opens when the mobilised strength of both sigma_d and that answer is at most the ratio:
  // with the ratio 1 % above the larger of the two the step runs no DEM, 1 % below it runs.
  // (The error estimate it shares with the strain gate is opened wide here, and closed in the
  // last case: no DEM answer predicts a sliding packing exactly.)
  const double phi = 25 * M_PI / 180, c = 50.0;
  const fem::Tensor<2, 3> h = compression(1e-4);
  double f_max = 0;
  {
    DemMaterialPoint probe(settings(), dem::testing::loaded_packing());
    const auto first = probe.update(h);
    probe.commit();
    const fem::SymmetricTensor<2, 3> predicted = first.stress + first.tangent * coupling::to_symmetric_tensor(coupling::to_eigen(h));
    f_max = std::max(mobilised(coupling::to_eigen(fem::Tensor<2, 3>(first.stress)), c, phi),
                     mobilised(coupling::to_eigen(fem::Tensor<2, 3>(predicted)), c, phi));
    ASSERT_GT(f_max, 0.0);
    ASSERT_LT(f_max, 0.9);
  }
  for (const auto &[factor, error_tolerance] : {std::pair{1.01, 1e30}, {0.99, 1e30}, {1.01, 0.0}})
    {
      auto s = std::make_shared<DemPointSettings>(*settings());
      s->skip_error_tolerance     = error_tolerance;
      s->surrogate_yield_ratio    = factor * f_max;
      s->surrogate_cohesion       = c;
      s->surrogate_friction_angle = phi;
      DemMaterialPoint mp(s, dem::testing::loaded_packing());
      mp.update(h);
      mp.commit();
      EXPECT_EQ(mp.field_values()[field(mp, "ran_dem [-]")], 1.0);
      EXPECT_NEAR(mp.field_values()[field(mp, "mobilised_strength [-]")],
                  mobilised(coupling::to_eigen(fem::Tensor<2, 3>(mp.stress())), c, phi), 1e-12);
      const auto runs0      = dem_update_stats().wall_s.size();
      const auto surrogate0 = dem_update_stats().surrogate_answers;
      mp.update(h);
      mp.commit();
      const bool inside = factor > 1.0 && error_tolerance > 0.0;
      EXPECT_EQ(dem_update_stats().wall_s.size(), runs0 + (inside ? 0 : 1)) << "factor " << factor;
      EXPECT_EQ(dem_update_stats().surrogate_answers, surrogate0 + (inside ? 1 : 0));
      EXPECT_EQ(mp.field_values()[field(mp, "ran_dem [-]")], inside ? 0.0 : 1.0);
    }
}

TEST(DemMaterialPoint, SurrogateNeverAnswersAtOrBeyondFailure)
{
  // A cohesionless surface with phi = 0 is reached by any deviator: the point always runs.
  // The error estimate is opened wide, so that the yield test is the only thing that closes it.
  auto s = std::make_shared<DemPointSettings>(*settings());
  s->skip_error_tolerance     = 1e30;
  s->surrogate_yield_ratio    = 0.99;
  s->surrogate_friction_angle = 0.0;
  DemMaterialPoint mp(s, dem::testing::loaded_packing());
  expect_every_step_runs_the_dem(mp, 3);
}
