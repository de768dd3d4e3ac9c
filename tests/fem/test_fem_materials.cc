// Closed-form materials at one point: stress values, yield consistency, and the consistent tangent
// against finite differences of update() (the property the global Newton relies on).
#include <gtest/gtest.h>

#include <cmath>

#include "fem/materials.h"

using namespace meniscus::fem;
using dealii::SymmetricTensor;
using dealii::Tensor;

namespace
{
Tensor<2, 3> sym_gradient(double xx, double yy, double zz, double xy, double xz, double yz)
{
  Tensor<2, 3> H;
  H[0][0] = xx, H[1][1] = yy, H[2][2] = zz;
  H[0][1] = H[1][0] = xy;
  H[0][2] = H[2][0] = xz;
  H[1][2] = H[2][1] = yz;
  return H;
}

/// Largest |C_ijkl - dsigma_ij/deps_kl| over all entries, by central differences, relative to |C|.
double tangent_error(MaterialPoint &m, const Tensor<2, 3> &H)
{
  const auto   r = m.update(H);
  const double h = 1e-8;
  double       err = 0, scale = r.tangent.norm();
  for (unsigned int k = 0; k < 3; ++k)
    for (unsigned int l = k; l < 3; ++l)
      {
        Tensor<2, 3> dH;
        dH[k][l] = dH[l][k] = 0.5 * h; // symmetric perturbation d eps_kl = h/2 (+ transpose)
        if (k == l)
          dH[k][l] = h;
        const auto sp = m.update(H + dH).stress, sm = m.update(H - dH).stress;
        for (unsigned int i = 0; i < 3; ++i)
          for (unsigned int j = 0; j < 3; ++j)
            {
              // d sigma = C_ijkl d eps_kl + C_ijlk d eps_lk = C_ijkl h by minor symmetry
              const double fd    = (sp[i][j] - sm[i][j]) / (2 * h);
              const double exact = r.tangent[i][j][k][l];
              err                = std::max(err, std::abs(fd - exact));
            }
      }
  m.update(H);
  return err / scale;
}

DruckerPragerParameters soil()
{
  DruckerPragerParameters p;
  p.youngs_modulus    = 2e7;
  p.poissons_ratio    = 0.3;
  p.cohesion          = 1e4;
  p.friction_angle    = 30 * M_PI / 180;
  p.dilatancy_angle   = 10 * M_PI / 180;
  p.hardening_modulus = 2e5;
  return p;
}
} // namespace

TEST(LinearElastic, UniaxialStrainGivesOedometricStress)
{
  const double          E = 1e7, nu = 0.25;
  LinearElasticMaterial m(E, nu);
  const auto            r = m.update(sym_gradient(-1e-3, 0, 0, 0, 0, 0));
  const double          M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  EXPECT_NEAR(r.stress[0][0], -M * 1e-3, 1e-9 * M);
  EXPECT_NEAR(r.stress[1][1], -nu / (1 - nu) * M * 1e-3, 1e-9 * M);
  EXPECT_NEAR(r.stress[0][1], 0.0, 1e-12 * M);
}

TEST(LinearElastic, UpdateIsRelativeToCommittedState)
{
  LinearElasticMaterial m(1e7, 0.3);
  m.update(sym_gradient(1e-3, 0, 0, 0, 0, 0));
  m.commit();
  const auto twice = m.update(sym_gradient(1e-3, 0, 0, 0, 0, 0)).stress;
  m.rollback();
  LinearElasticMaterial fresh(1e7, 0.3);
  const auto            once = fresh.update(sym_gradient(2e-3, 0, 0, 0, 0, 0)).stress;
  EXPECT_NEAR((twice - once).norm(), 0.0, 1e-9 * once.norm());
  EXPECT_NEAR((m.stress() - once / 2).norm(), 0.0, 1e-9 * once.norm()); // rollback: committed state
}

TEST(DruckerPrager, ConeReturnLandsOnTheYieldSurface)
{
  DruckerPragerMaterial m(soil());
  // Compression plus shear well beyond the elastic limit.
  const auto r = m.update(sym_gradient(-2e-3, -1e-3, -1e-3, 4e-3, 0, 1e-3));
  EXPECT_GT(m.equivalent_plastic_strain(), 0.0);
  EXPECT_NEAR(m.yield_function(r.stress, m.equivalent_plastic_strain()), 0.0, 1e-8 * r.stress.norm());
  EXPECT_EQ(m.field_values()[1], 1.0); // cone, not apex
}

TEST(DruckerPrager, ApexReturnInTension)
{
  DruckerPragerMaterial m(soil());
  const auto            r = m.update(sym_gradient(2e-3, 2e-3, 2e-3, 1e-5, 0, 0));
  EXPECT_EQ(m.field_values()[1], 2.0);
  EXPECT_NEAR(dealii::deviator(r.stress).norm(), 0.0, 1e-9 * r.stress.norm());
  EXPECT_NEAR(m.yield_function(r.stress, m.equivalent_plastic_strain()), 0.0, 1e-8 * r.stress.norm());
}

// The finite-difference error of a central difference with h = 1e-8 on stresses ~1e5 Pa is
// ~1e-7 relative; a wrong term in the tangent gives errors of order one.
TEST(DruckerPrager, ConsistentTangentMatchesFiniteDifferencesOnTheCone)
{
  DruckerPragerMaterial m(soil());
  EXPECT_LT(tangent_error(m, sym_gradient(-2e-3, -1e-3, -1e-3, 4e-3, 0, 1e-3)), 1e-5);
  EXPECT_EQ(m.field_values()[1], 1.0);
}

TEST(DruckerPrager, ConsistentTangentMatchesFiniteDifferencesAtTheApex)
{
  DruckerPragerMaterial m(soil());
  EXPECT_LT(tangent_error(m, sym_gradient(2e-3, 2e-3, 2e-3, 1e-5, 0, 0)), 1e-5);
  EXPECT_EQ(m.field_values()[1], 2.0);
}

TEST(DruckerPrager, ElasticTangentBelowYield)
{
  DruckerPragerMaterial m(soil());
  EXPECT_LT(tangent_error(m, sym_gradient(-1e-5, -1e-5, 0, 1e-6, 0, 0)), 1e-6);
  EXPECT_EQ(m.field_values()[1], 0.0);
}

TEST(DruckerPrager, VonMisesLimitIsCohesionInPlaneStrainMatching)
{
  // phi = 0 with plane-strain matching: sqrt(J2) <= c, i.e. Tresca's (sigma1 - sigma3)/2 <= c
  // at plane-strain collapse.
  DruckerPragerParameters p;
  p.cohesion = 1e4;
  DruckerPragerMaterial m(p);
  const auto            r = m.update(sym_gradient(0, 0, 0, 1e-2, 0, 0)); // simple shear, far beyond yield
  EXPECT_NEAR(r.stress[0][1], 1e4, 1e-8 * 1e4);
}

TEST(DruckerPrager, PackUnpackRoundTripAndRollback)
{
  DruckerPragerMaterial a(soil());
  const auto            H = sym_gradient(-2e-3, -1e-3, -1e-3, 4e-3, 0, 1e-3);
  a.update(H);
  a.commit();
  std::vector<char> buffer;
  a.pack(buffer);
  DruckerPragerMaterial b(soil());
  std::size_t           pos = 0;
  b.unpack(buffer, pos);
  EXPECT_EQ(pos, buffer.size());
  EXPECT_EQ((a.update(H).stress - b.update(H).stress).norm(), 0.0);
  const auto committed = (a.rollback(), a.stress());
  a.update(10 * H);
  a.rollback();
  EXPECT_EQ((a.stress() - committed).norm(), 0.0);
}

TEST(MohrCoulomb, MobilisationIsOneOnTheSurfaceAndZeroAtAnIsotropicStress)
{
  // Cohesionless, phi = 30 deg: sin(phi) = 1/2, so the surface is s1 = 3 s3 (compression
  // positive). Stresses here are tension positive, as every stress of the code.
  const double phi = M_PI / 6;
  SymmetricTensor<2, 3> s;
  s[0][0] = -100, s[1][1] = -300, s[2][2] = -200; // s1 = 300, s3 = 100
  EXPECT_NEAR(mohr_coulomb_mobilisation(s, 0.0, phi), 1.0, 1e-14);
  s[1][1] = -200; // s1 = 200, s3 = 100: (100) / (300 / 2)
  EXPECT_NEAR(mohr_coulomb_mobilisation(s, 0.0, phi), 2.0 / 3.0, 1e-14);
  SymmetricTensor<2, 3> iso = -150.0 * dealii::unit_symmetric_tensor<3>();
  EXPECT_NEAR(mohr_coulomb_mobilisation(iso, 0.0, phi), 0.0, 1e-14);
  // phi = 0: Tresca, f = (s1 - s3) / (2 c), whatever the mean stress, tension included
  SymmetricTensor<2, 3> t;
  t[0][0] = 40, t[1][1] = 10, t[2][2] = 20;
  EXPECT_NEAR(mohr_coulomb_mobilisation(t, 25.0, 0.0), 30.0 / 50.0, 1e-14);
  // cohesive-frictional in tension: apex at (s1 + s3) sin(phi) = -2 c cos(phi)
  const double c = 10.0, apex = -2 * c * std::cos(phi) / std::sin(phi); // s1 + s3 there
  // (tension positive: s1 + s3 = -2 k for the stress k I)
  SymmetricTensor<2, 3> u = -0.5 * (apex - 1.0) * dealii::unit_symmetric_tensor<3>();
  EXPECT_TRUE(std::isinf(mohr_coulomb_mobilisation(u, c, phi)));
  u = -0.5 * (apex + 1.0) * dealii::unit_symmetric_tensor<3>();
  EXPECT_EQ(mohr_coulomb_mobilisation(u, c, phi), 0.0);
}

TEST(MohrCoulomb, MobilisationDoesNotDependOnTheAxes)
{
  // The principal stresses of a stress rotated by 40 deg about z are those it had.
  SymmetricTensor<2, 3> d;
  d[0][0] = -120, d[1][1] = -310, d[2][2] = -200;
  const double a = 40 * M_PI / 180, co = std::cos(a), si = std::sin(a);
  Tensor<2, 3> R;
  R[0][0] = co, R[0][1] = -si, R[1][0] = si, R[1][1] = co, R[2][2] = 1;
  const SymmetricTensor<2, 3> r = dealii::symmetrize(Tensor<2, 3>(R * Tensor<2, 3>(d) * dealii::transpose(R)));
  ASSERT_GT(std::abs(r[0][1]), 50.0);
  const double phi = 33 * M_PI / 180, c = 20;
  const double expected = (310.0 - 120.0) / ((310.0 + 120.0) * std::sin(phi) + 2 * c * std::cos(phi));
  EXPECT_NEAR(mohr_coulomb_mobilisation(r, c, phi), expected, 1e-12);
  EXPECT_NEAR(mohr_coulomb_mobilisation(d, c, phi), expected, 1e-12);
}
